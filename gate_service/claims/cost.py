"""An up-front estimate of what evaluating a claim will cost, before any of it runs.

The estimate is a deterministic function of the spec and the shape of its data
(units after `where`, folds of each cross-validation, features per model, draws):
never of the machine's load. The service refuses a claim whose estimate exceeds
its time limit (422, the estimate in the message), so the same spec on the same
data is refused or evaluated the same way every time; the wall-clock limit of the
evaluation pool is only a backstop for what the estimate misses.

Rates are seconds on the reference machine (one core of the 2-core development
machine, scikit-learn 1.x), measured by fitting each model on normal noise:

- random forest (100 trees, all features per split): 0.06 s + 9e-6 s x n log2 n x p
  per fit (n training units, p features);
- gradient boosting (100 stages of depth 3): 0.03 s + 3.5e-6 s x n log2 n x p;
- kNN and ridge fitted per fold: 2e-3 s per fit; ridge under leave-one-unit-out
  is a closed form and a model of one feature with two values only orients it
  (`predictors.orientation_only`; still one fit per fold for trees);
- the bootstrap: 8e-8 s per draw and unit (a beats_baseline claim with its three
  baselines took 0.52 s for 10,000 draws on 812 units; an association 0.18 s).

The claim that prompted this (random forest under leave-one-unit-out on 812 units,
10,000 draws; 22 minutes) is estimated at about 37 minutes: 812 folds x 4 models.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from schemas.claims import BeatsBaselineClaim, ClaimBase, LeaveOneGroupOut, ModelPredictor

from .base import ClaimData, ClaimRefused, Inconclusive
from .frame import Frame, build_frame

FOREST_FIXED = 0.06
FOREST_RATE = 9e-6
BOOSTING_RATE = 3.5e-6
BOOSTING_FIXED = 0.03
SMALL_FIT = 2e-3
BOOTSTRAP_RATE = 8e-8


@dataclass(frozen=True)
class Cost:
    """An estimate of one evaluation.

    Attributes:
        seconds: estimated wall time on the reference machine.
        fits: model fits the cross-validations need (every fold of every model).
        detail: what the estimate counts, for the refusal message.
    """

    seconds: float
    fits: int
    detail: str


def fit_seconds(model: str, n_train: int, n_features: int) -> float:
    """Seconds of one fit of `model` on `n_train` units with `n_features` features."""
    size = max(n_train, 2) * math.log2(max(n_train, 2)) * max(n_features, 1)
    if model == "random_forest":
        return FOREST_FIXED + FOREST_RATE * size
    if model == "gradient_boosting":
        return BOOSTING_FIXED + BOOSTING_RATE * size
    return SMALL_FIT


def _folds(cv: object, frame: Frame) -> int:
    if isinstance(cv, LeaveOneGroupOut):
        try:
            return len(set(frame.keys(cv.leave_one_group_out)))
        except ClaimRefused:
            return frame.n
    return frame.n


def _entity_features(data: ClaimData, key: str | None) -> int:
    kind = data.experiment.entities.get(key or "")
    known = data.entities.get(kind or "", {})
    counts = [len(a.get("features") or {}) for a in known.values() if isinstance(a, dict)]
    return max(counts, default=1)


def _width(predictor: ModelPredictor, data: ClaimData) -> int:
    keys = list(data.experiment.entities)
    if predictor.features in ("pair_difference", "target", "source"):
        return max((_entity_features(data, key) for key in keys), default=1)
    return len(predictor.features)


def _model_fits(
    spec: BeatsBaselineClaim, frame: Frame, data: ClaimData
) -> list[tuple[str, int, int, int]]:
    """(model, folds, n_train, features) of every cross-validated model the claim fits."""
    from .baselines import baseline_fit

    out: list[tuple[str, int, int, int]] = []
    predictor = spec.predictor
    if isinstance(predictor, ModelPredictor):
        folds = _folds(predictor.cv, frame)
        if not (predictor.model == "ridge" and folds == frame.n):
            n_train = frame.n - frame.n // max(folds, 1)
            out.append((predictor.model, folds, n_train, _width(predictor, data)))
    fit = baseline_fit(spec)
    folds = _folds(fit.cv, frame)
    n_train = frame.n - frame.n // max(folds, 1)
    target_features = max((_entity_features(data, k) for k in data.experiment.entities), default=1)
    for features in (target_features, 1, 1):  # target_prior, scratch_only, class_bit
        if fit.model == "ridge" and (folds == frame.n or features == 1):
            continue
        out.append((fit.model, folds, n_train, features))
    return out


def estimate(spec: ClaimBase, data: ClaimData) -> Cost:
    """The estimated cost of evaluating `spec` on `data` (deterministic; see the module)."""
    try:
        frame = build_frame(spec, data)
    except (Inconclusive, ClaimRefused):
        return Cost(0.0, 0, "no units to evaluate")
    n_boot = int(getattr(spec, "n_boot", 0) or 0)
    seconds = BOOTSTRAP_RATE * n_boot * frame.n
    parts = [f"{n_boot:,} bootstrap draws over {frame.n:,} units"]
    fits = 0
    if isinstance(spec, BeatsBaselineClaim):
        for model, folds, n_train, features in _model_fits(spec, frame, data):
            fits += folds
            seconds += folds * fit_seconds(model, n_train, features)
            parts.append(f"{folds:,} {model} fits on {n_train:,} units x {features} features")
    return Cost(seconds, fits, "; ".join(parts))
