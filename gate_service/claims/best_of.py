"""`best_of`: the best of m model predictors, decided so that the selection cannot pass it.

Each candidate (a model on a feature set, with its cross-validation) is fitted
once, exactly as a `beats_baseline` predictor is (`predictors.model_predictions`),
and held fixed. The estimate is the best held-out metric among them (the
largest correlation, or the most negative for `direction: negative`); the
verdict names the selected candidate and lists every candidate's value in
``tests["selection"]``.

Choosing the best of m and then testing it at level 1 - alpha passes a null
far more often than alpha (each of m noise candidates gets its own chance).
The decision therefore uses the selected candidate's interval at the
Bonferroni level 1 - alpha/m, under the claim's bootstrap scheme (the
interval `resampling.reported_interval` reports for it): the claim passes iff
that interval lies wholly on the claimed side of 0. Bonferroni holds for the
maximum because the selected candidate's interval excludes 0 only if some
candidate's level-(1 - alpha/m) interval does, and each does so with
probability at most alpha/m under its null. `p_boot` is the Bonferroni
p, min(1, m x the selected candidate's bootstrap p). The plain (1 - alpha)
interval of the selected candidate (what a paper prints beside "best of m")
is reported too, in ``tests["selection"]["unadjusted_ci"]``, marked as not
selection-adjusted.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gate_service.stats import bootstrap_correlation
from schemas import ExperimentSpec
from schemas.claims import BestOfCandidate, BestOfClaim

from .association import permutation_draws
from .base import (
    ClaimData,
    ClaimRefused,
    Evaluation,
    Inconclusive,
    Report,
    finite,
    interval,
    level_text,
    metric_value,
    p_text,
    plain,
    pvalue,
)
from .beats_baseline import validate_model_predictor
from .checks import measure
from .frame import FloatArray, Frame, build_frame
from .names import source_key, target_key
from .predictors import claim_matrix, folds, model_predictions
from .resampling import (
    MIN_CORRELATION_UNITS,
    bootstrap_interval,
    correlation_power,
    point_correlation,
    resampling,
)
from .selection_permutation import Candidate, selection_permutation_test

#: the unit table is enough (see `registry.ClaimKind`)
NEEDS_ROWS = False


def validate(spec: BestOfClaim, experiment: ExperimentSpec, unit: tuple[str, ...]) -> None:
    """Registration-time checks of the outcome and of every candidate's features and cv."""
    measure("outcome", spec.outcome, experiment)
    for index, candidate in enumerate(spec.candidates):
        validate_model_predictor(f"candidates[{index}]", candidate, spec, experiment, unit)
    labels = [label(c) for c in spec.candidates]
    repeated = sorted({name for name in labels if labels.count(name) > 1})
    if repeated:
        raise ClaimRefused(
            f"candidates: labels repeat ({repeated}); give each candidate a distinct label"
        )


def label(candidate: BestOfCandidate) -> str:
    """The candidate's label, or ``model:features`` (a list of features: its length)."""
    if candidate.label is not None:
        return candidate.label
    features = candidate.features
    named = features if isinstance(features, str) else f"{len(features)}_features"
    return f"{candidate.model}:{named}"


def bonferroni_alpha(spec: BestOfClaim) -> float:
    """alpha / m: the two-sided level of each candidate's test, m = the candidates."""
    return spec.alpha / len(spec.candidates)


def _predictions(
    spec: BestOfClaim, frame: Frame, data: ClaimData, y: FloatArray
) -> list[tuple[str, FloatArray, float | None]]:
    out = []
    for candidate in spec.candidates:
        values = model_predictions(
            candidate,
            frame,
            data,
            y,
            spec.seed,
            source=source_key(data.experiment),
            target=target_key(data.experiment),
        )
        out.append((label(candidate), values, point_correlation(values, y, spec.metric)))
    return out


def _best(
    spec: BestOfClaim, candidates: list[tuple[str, FloatArray, float | None]]
) -> tuple[str, FloatArray, float]:
    defined = [(name, values, metric) for name, values, metric in candidates if metric is not None]
    if not defined:
        raise Inconclusive("every candidate's predictions are constant: no correlation")
    sign = 1.0 if spec.direction == "positive" else -1.0
    # max keeps the first of equal values: the earlier candidate in the spec wins a tie
    return max(defined, key=lambda c: sign * c[2])


def evaluate(spec: BestOfClaim, data: ClaimData, report: Report) -> Evaluation:
    frame = build_frame(spec, data)
    report.n_units, report.n_rows = frame.n, frame.total_rows
    y = frame.numeric(spec.outcome)
    scheme = resampling(spec, frame, minimum=MIN_CORRELATION_UNITS, what="a correlation")
    scheme.record(report)
    m = len(spec.candidates)
    adjusted_alpha = bonferroni_alpha(spec)
    report.ci_level = 1.0 - adjusted_alpha
    report.power = correlation_power(frame.n, adjusted_alpha)
    if float(y.min()) == float(y.max()):
        raise Inconclusive(f"{spec.outcome} is constant over the {frame.n} units: no correlation")

    candidates = _predictions(spec, frame, data, y)
    selected, values, best = _best(spec, candidates)
    report.metric = metric_value(spec.metric, best)
    report.estimate = best

    def run_at(alpha: float) -> tuple[Any, Any]:
        at_level = spec.model_copy(update={"alpha": alpha})
        return bootstrap_interval(
            at_level,
            scheme,
            lambda resampled, bootstrap: bootstrap_correlation(
                values, y, resampled, kind=spec.metric, options=bootstrap
            ),
            what=f"the selected candidate's {spec.metric} correlation",
            support=(-1.0, 1.0),
        )

    _, adjusted = run_at(adjusted_alpha)
    _, plain_interval = run_at(spec.alpha)
    p_selected = adjusted.p
    adjusted_p = min(1.0, m * p_selected)
    adjusted.record(report)
    report.p_boot = adjusted_p
    report.tests["selection"] = {
        "candidates": [{"label": name, "metric": finite(metric)} for name, _, metric in candidates],
        "selected": selected,
        "m": m,
        "correction": "bonferroni",
        "level": 1.0 - adjusted_alpha,
        "ci": [finite(adjusted.ci[0]), finite(adjusted.ci[1])],
        "p_selected": finite(p_selected),
        "p_bonferroni": finite(adjusted_p),
        "unadjusted_level": 1.0 - spec.alpha,
        "unadjusted_ci": [finite(plain_interval.ci[0]), finite(plain_interval.ci[1])],
        "unadjusted_note": "the selected candidate's plain interval: NOT selection-adjusted "
        "(what a paper prints beside 'best of m'); the decision uses the Bonferroni interval",
        "held_fixed": "every candidate fitted once under its cv; only the evaluation is resampled",
    }
    low, high = adjusted.ci
    holds = low > 0.0 if spec.direction == "positive" else high < 0.0
    side = "above 0" if spec.direction == "positive" else "below 0"
    head = (
        f"best of {m} candidates: {selected} {spec.metric} {plain(best)}, "
        f"Bonferroni {level_text(adjusted_alpha)} CI {interval(adjusted.ci)} "
        f"(unadjusted {level_text(spec.alpha)} CI {interval(plain_interval.ci)}, "
        f"p = {pvalue(adjusted_p)} adjusted for the selection)"
    )
    if not holds:
        return report.build("fail", f"{head} does not lie wholly {side}")
    if scheme.scheme.kind != "iid":
        return report.build("pass", f"{head} lies {side}")
    independent, why = _permutation_holds(
        spec, frame, data, y, [values for _, values, _ in candidates], best, report
    )
    if not independent:
        return report.build("fail", f"{head} lies {side}, but {why}")
    return report.build("pass", f"{head} lies {side}, and {why}")


def _permutation_holds(
    spec: BestOfClaim,
    frame: Frame,
    data: ClaimData,
    y: FloatArray,
    observed: list[FloatArray],
    best: float,
    report: Report,
) -> tuple[bool, str]:
    """The refit permutation test of a pass on iid units (`selection_permutation`): its
    one-sided p of the best metric below alpha / 2, and why in words; recorded in
    ``tests["permutation"]``."""
    level = spec.alpha / 2.0
    candidates = []
    for candidate in spec.candidates:
        matrix, _ = claim_matrix(
            candidate.features,
            frame,
            data,
            source=source_key(data.experiment),
            target=target_key(data.experiment),
        )
        candidates.append(Candidate(candidate.model, matrix, folds(candidate.cv, frame)))
    sign = 1.0 if spec.direction == "positive" else -1.0
    test = selection_permutation_test(
        candidates,
        observed,
        y,
        kind=spec.metric,
        sign=sign,
        best=sign * best,
        draws=permutation_draws(level),
        rng=np.random.default_rng([spec.seed, 4]),
        seed=spec.seed,
    )
    holds = test.p < level
    report.tests["permutation"] = {
        "p": test.p,
        "p_decision": min(1.0, test.p * spec.alpha / level),
        "exact": False,
        "n_permutations": test.n_permutations,
        "capped": test.capped,
        "min_attainable_p": test.min_attainable_p,
        "level": level,
        "note": "iid units: every candidate refitted on each permutation of the outcome, "
        "the best selected again; a pass needs the Bonferroni interval and this p below "
        "the level",
    }
    capped = f", {test.n_permutations} refits: capped" if test.capped else ""
    why = (
        f"the refit permutation p of the selection {p_text(test.p)} "
        f"{'<' if holds else '>='} {level:g}{capped}"
    )
    return holds, why
