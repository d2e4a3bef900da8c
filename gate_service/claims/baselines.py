"""The predictions a `beats_baseline` claim is compared with: the standard trivial
baselines, the zero baseline, and the within-class check.

Each predictor, the claim's included, is a `Predictions`: its held-out
predictions of the outcome (fitted once, then held fixed while the evaluation
is bootstrapped), their point metric, and the `Fit` (model and
cross-validation) that made them.

Choices:
- Every standard baseline (target_prior, scratch_only, class_bit) is computed
  wherever the data allow and reported; those named in `spec.baselines`
  compete (`Predictions.competes`); the others are reported with a note. A
  baseline the data do not allow has metric None and a note saying why.
- Baselines are fitted "the same way" as the claim (`baseline_fit`): the
  claim's model (ridge for a covariate predictor, which has no model of its
  own) under `spec.baseline_cv`, which defaults to the claim's own cv
  (leave-one-unit-out for a covariate predictor): the paper's "identically
  trained regressor". A held-out unit's outcome never enters its own
  prediction (`predictors.cross_validated`); each baseline reports its cv.
- target_prior is the same model on the target's features only; it is
  skipped (noted) when the claim's features already are the target's.
- scratch_only uses the measure `requires_measure`, else the experiment's
  ``roles.scratch``, as its single feature.
- class_bit is the indicator "target class == arm" (the experiment's
  ``roles.class``: a covariate, else that attribute of the target's entity;
  when no target is an arm, the largest class plays "arm"), fitted like the
  others. Roles are declared, never guessed from names (`roles`).
- `zero_correlation` (metric 0, no predictions) always competes: a claim must
  at least beat no predictive power.
- The decision (`beats_baseline.decide`) is an intersection-union test over
  every competing baseline; `Predictions.result` reports each one's gap to
  the claim and its interval.
- within_class: the claim's (fixed) predictions correlated with the outcome
  inside the largest class of targets, with its bootstrap interval under
  the claim's scheme. A check, not a competing predictor: always reported
  (tests["within_class"] and a baseline entry); it decides only when
  "within_class" is listed in `spec.baselines`. Not computable (one class,
  too few units) does not block the claim.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from gate_service.stats import bootstrap_correlation
from schemas.claims import BeatsBaselineClaim, CovariatePredictor, LeaveOneGroupOut
from schemas.verdicts import BaselineResult

from .base import ClaimData, ClaimRefused, Inconclusive, interval, level_text
from .frame import FloatArray, Frame
from .names import class_role, scratch_measure, target_key
from .predictors import cross_validated, entity_matrix, folds
from .resampling import MIN_CORRELATION_UNITS, bootstrap_interval, point_correlation, resampling
from .roles import class_fallback, declared_by

STANDARD = ("target_prior", "scratch_only", "class_bit")
#: The trivial baseline of no predictive power (the paper's "zero correlation").
ZERO = "zero_correlation"
WITHIN_CLASS = "within_class"
ARM = "arm"


@dataclass(frozen=True)
class Fit:
    """How predictions are fitted: `model` under the cross-validation `cv`.

    Every unit's prediction comes from a fit on the other folds only.
    """

    model: str
    cv: Literal["leave_one_unit_out"] | LeaveOneGroupOut

    @property
    def cv_name(self) -> str:
        """``leave_one_unit_out`` or ``leave_one_group_out:<key>``."""
        return cv_name(self.cv)

    def predict(self, matrix: FloatArray, y: FloatArray, frame: Frame, seed: int) -> FloatArray:
        """(n,) out-of-fold predictions of y (n,) from the features `matrix` (n, p)."""
        return cross_validated(self.model, matrix, y, folds(self.cv, frame), seed)


@dataclass(frozen=True, eq=False)
class Predictions:
    """One predictor of the outcome, held fixed while the evaluation is bootstrapped.

    Attributes:
        name: the claim's metric name for the claim, else the baseline's name.
        values: (n,) held-out predictions; None where there are none (the zero
            baseline, or a baseline the data do not allow).
        metric: the point metric of `values` against the outcome; None where
            undefined or not applicable (0.0 for the zero baseline).
        fit: how `values` were fitted; None for a covariate read as it is, the
            zero baseline, or a baseline that was not fitted.
        note: why it does not apply, or how it enters the decision.
        competes: whether the decision compares the claim with it.
    """

    name: str
    values: FloatArray | None
    metric: float | None
    fit: Fit | None = None
    note: str | None = None
    competes: bool = False

    def result(
        self, gap: float | None = None, gap_ci: tuple[float, float] | None = None
    ) -> BaselineResult:
        return BaselineResult(
            name=self.name,
            value=self.metric,
            note=self.note,
            gap=gap,
            gap_ci=gap_ci,
            cv=None if self.fit is None else self.fit.cv_name,
        )


def cv_name(cv: Literal["leave_one_unit_out"] | LeaveOneGroupOut) -> str:
    """A cross-validation scheme as the verdict states it."""
    if isinstance(cv, LeaveOneGroupOut):
        return f"leave_one_group_out:{cv.leave_one_group_out}"
    return cv


def baseline_fit(spec: BeatsBaselineClaim) -> Fit:
    """The claim's model (ridge for a covariate) under `spec.baseline_cv`, default the claim's cv.

    A covariate predictor has no cv of its own; its baselines then default to
    leave-one-unit-out.
    """
    predictor = spec.predictor
    if isinstance(predictor, CovariatePredictor):
        return Fit("ridge", spec.baseline_cv or "leave_one_unit_out")
    return Fit(predictor.model, spec.baseline_cv or predictor.cv)


def target_classes(frame: Frame, data: ClaimData) -> list[str] | None:
    """Each unit's target class, read as the experiment's ``roles.class`` says: a
    covariate of that name, else that attribute of the target's entity; None when no
    class is declared or some unit has none (`class_missing` says which)."""
    return _classes(frame, data)[0]


def class_missing(frame: Frame, data: ClaimData) -> str:
    """Why `target_classes` is None: the missing role or field, in words."""
    return _classes(frame, data)[1] or "the target class is readable"


def _classes(frame: Frame, data: ClaimData) -> tuple[list[str] | None, str | None]:
    classes, missing = _declared_classes(frame, data)
    fallback = class_fallback(data.experiment)
    if classes is None and fallback is not None:
        try:
            return [str(v) for v in frame.values(fallback)], None
        except ClaimRefused:
            pass
    return classes, missing


def _declared_classes(frame: Frame, data: ClaimData) -> tuple[list[str] | None, str | None]:
    experiment = data.experiment
    role = class_role(experiment)
    if role is None:
        return None, f"no target class: {declared_by(experiment, 'class')}"
    if role in experiment.covariates:
        try:
            return [str(v) for v in frame.values(role)], None
        except ClaimRefused as error:
            return None, f"no target class: covariate {role!r} ({error})"
    target = target_key(experiment)
    if target is None or target not in experiment.entities or target not in frame.unit:
        return None, (
            f"no target class: roles.class {role!r} is an entity attribute, but the claim's "
            "units have no entity-mapped roles.target"
        )
    kind = experiment.entities[target]
    known = data.entities.get(kind, {})
    names = frame.values(target)
    classes = [known.get(name, {}).get(role) for name in names]
    lacking = sorted({str(n) for n, c in zip(names, classes, strict=True) if not isinstance(c, str)})
    if lacking:
        return None, (
            f"no target class: entities {kind} {lacking[:3]}{' ...' if len(lacking) > 3 else ''} "
            f"have no text attribute {role!r} (roles.class)"
        )
    return [str(c) for c in classes], None


def _largest(classes: list[str]) -> str:
    counts = Counter(classes)
    return min(counts, key=lambda c: (-counts[c], c))


def _features(name: str, spec: BeatsBaselineClaim, frame: Frame, data: ClaimData) -> FloatArray:
    """A standard baseline's (n, p) features; ClaimRefused/Inconclusive say why there are none."""
    experiment = data.experiment
    if name == "target_prior":
        target = target_key(experiment)
        if target is None or target not in experiment.entities:
            missing = (
                declared_by(experiment, "target")
                if target is None
                else f"roles.target {target!r} has no entity kind"
            )
            raise Inconclusive(f"needs the target's features: {missing}")
        if (
            not isinstance(spec.predictor, CovariatePredictor)
            and spec.predictor.features == "target"
        ):
            raise Inconclusive("identical to the claim's predictor (features: target)")
        matrix, _ = entity_matrix(frame, data, target)
        return matrix
    if name == "scratch_only":
        measure = scratch_measure(spec, experiment)
        if measure is None:
            raise Inconclusive(
                f"needs a scratch measure: {declared_by(experiment, 'scratch')} (or name "
                "the claim's requires_measure)"
            )
        if measure not in experiment.measures:
            raise Inconclusive(f"the experiment has no measure {measure!r}")
        if measure == spec.outcome:
            raise Inconclusive(f"{measure!r} is the outcome itself")
        return frame.numeric(measure)[:, np.newaxis]
    classes = target_classes(frame, data)
    if classes is None:
        raise Inconclusive(class_missing(frame, data))
    positive = ARM if ARM in classes else _largest(classes)
    bit = np.array([c == positive for c in classes], dtype=np.float64)
    if bit.min() == bit.max():
        raise Inconclusive(f"every target is {'an' if positive == ARM else 'of class'} {positive}")
    return bit[:, np.newaxis]


def standard_baselines(
    spec: BeatsBaselineClaim, frame: Frame, data: ClaimData, y: FloatArray
) -> list[Predictions]:
    """The three standard baselines, in `STANDARD` order, each fitted by `baseline_fit`."""
    fit = baseline_fit(spec)
    out = []
    for name in STANDARD:
        values: FloatArray | None = None
        metric: float | None = None
        note: str | None = None
        try:
            values = fit.predict(_features(name, spec, frame, data), y, frame, spec.seed)
            metric = point_correlation(values, y, spec.metric)
            if metric is None:
                note = "predictions are constant: metric undefined"
        except (Inconclusive, ClaimRefused) as error:
            note = error.reason if isinstance(error, Inconclusive) else str(error)
        competes = name in spec.baselines
        if not competes:
            note = "; ".join(filter(None, [note, "reported only: not among the claim's baselines"]))
        out.append(Predictions(name, values, metric, fit, note, competes))
    return out


def zero_baseline() -> Predictions:
    return Predictions(
        ZERO,
        None,
        0.0,
        note="no predictive power: always applicable, so a claim must at least beat 0",
        competes=True,
    )


def within_class(
    spec: BeatsBaselineClaim, frame: Frame, data: ClaimData, claim: FloatArray, y: FloatArray
) -> dict[str, Any]:
    """The claim's predictions (n,) against y (n,) inside the largest class of targets."""
    classes = target_classes(frame, data)
    entry: dict[str, Any] = {
        "class": None,
        "n_units": 0,
        "metric": None,
        "ci": None,
        "p_boot": None,
        "note": None,
    }
    if classes is None:
        entry["note"] = class_missing(frame, data)
        return entry
    if len(set(classes)) < 2:
        entry["note"] = "a single class of targets: the class split removes nothing"
    largest = _largest(classes)
    mask = np.array([c == largest for c in classes])
    entry["class"], entry["n_units"] = largest, int(mask.sum())
    entry["metric"] = point_correlation(claim[mask], y[mask], spec.metric)
    if entry["metric"] is None:
        entry["note"] = f"the correlation is undefined within {largest}"
        return entry
    try:
        sub = resampling(
            spec,
            frame.subset(mask),
            minimum=MIN_CORRELATION_UNITS,
            what=f"a within-{largest} correlation",
        )
        _, reported = bootstrap_interval(
            spec,
            sub,
            lambda resampled, bootstrap: bootstrap_correlation(
                claim[mask], y[mask], resampled, kind=spec.metric, options=bootstrap
            ),
            what=f"the within-{largest} correlation",
            support=(-1.0, 1.0),
        )
    except Inconclusive as error:
        entry["note"] = f"no interval: {error.reason}"
        return entry
    entry["ci"], entry["p_boot"] = list(reported.ci), reported.p
    entry["interval"] = reported.method
    return entry


def within_class_result(spec: BeatsBaselineClaim, within: dict[str, Any]) -> BaselineResult:
    """The within-class check as a baseline entry (it never competes)."""
    ci = within["ci"]
    if within["class"] is None:
        return BaselineResult(
            name=WITHIN_CLASS,
            value=None,
            note=f"not computed: {within['note']}; a check, not a competing predictor",
        )
    ci_note = f"{level_text(spec.alpha)} CI {interval(tuple(ci))}" if ci else within["note"]
    return BaselineResult(
        name=WITHIN_CLASS,
        value=within["metric"],
        note=f"the claim's {spec.metric} within {within['class']} (n = {within['n_units']}): "
        f"{ci_note}; a check, not a competing predictor",
    )
