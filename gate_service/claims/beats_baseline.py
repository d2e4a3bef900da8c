"""`beats_baseline`: does a predictor beat every applicable trivial baseline?

The claim's predictor and every standard baseline are fitted once (each with
its stated cross-validation) and held fixed; the bootstrap resamples only the
evaluation. The decision is an intersection-union test (DESIGN §6): on the
same draws, the gap corr(claim, y) - corr(b, y) for every competing baseline
b (the listed, computable ones, and `zero_correlation`, whose gap is
corr(claim, y)), and the minimum of those gaps within each draw. The claim
passes iff the interval of that minimum lies above `margin` (which implies
every gap's percentile interval does). The strongest baseline (best point
metric; its point gap is the minimum point gap) is reported, never used alone
to decide: testing against it only passed a claim tied with one baseline and
slightly better than another 8-10% of the time at a nominal 2.5%.

`evaluate` runs three parts, each its own function:
1. `claim_predictions`: the claim's held-out predictions and their metric;
2. `baselines.standard_baselines` / `zero_baseline` / `within_class`: the
   predictions and values it is compared with (see `baselines` for the
   choices);
3. `decide`: the intersection-union decision, its interval and the verdict's
   reason.
The claim's power is `claim_power` (the design's minimum detectable
correlation).

Cross-validation: the claim's is `predictor.cv` (a covariate is read as it
is); the baselines' is `baseline_cv`, by default the claim's own
(leave-one-unit-out for a covariate predictor). Both are reported:
`tests["cross_validation"]` and each baseline's `cv`. Why that default:
docs/claims.md.

The strongest competing baseline is the one with the best point metric
(`zero_correlation` when every computed baseline scores at most 0 or none
applies; a real baseline wins a tie with zero). The baseline that binds is
the one whose own gap interval reaches lowest; the reason names it. If
"within_class" is listed in `spec.baselines`, an interval of the
within-class correlation not wholly above 0 makes the claim fail.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from gate_service.stats import BootstrapOptions, BootstrapResult, ResamplingScheme
from gate_service.stats.bootstrap import CorrelationGapsResult, bootstrap_correlation_gaps
from schemas import ExperimentSpec
from schemas.claims import (
    BeatsBaselineClaim,
    ClaimBase,
    CovariatePredictor,
    LeaveOneGroupOut,
    ModelPredictor,
)
from schemas.verdicts import PowerReport

from .applicability import nothing_applies, skipped_warnings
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
    plain,
    signed,
)
from .baselines import (
    ZERO,
    Fit,
    Predictions,
    baseline_fit,
    cv_name,
    standard_baselines,
    within_class,
    within_class_result,
    zero_baseline,
)
from .checks import in_unit, label, measure, numeric_covariate
from .frame import FloatArray, Frame, build_frame
from .names import source_key, target_key
from .predictors import covariate_predictions, model_predictions
from .resampling import (
    MIN_CORRELATION_UNITS,
    Resampling,
    bootstrap_interval,
    correlation_power,
    point_correlation,
    reported_interval,
    resampling,
)
from .roles import declared_by

#: the unit table is enough (see `registry.ClaimKind`)
NEEDS_ROWS = False


def validate(spec: BeatsBaselineClaim, experiment: ExperimentSpec, unit: tuple[str, ...]) -> None:
    """Registration-time checks of the outcome, the predictor's features and cv, baseline_cv."""
    measure("outcome", spec.outcome, experiment)
    _check_cv("baseline_cv", spec.baseline_cv, spec, experiment, unit)
    predictor = spec.predictor
    if isinstance(predictor, CovariatePredictor):
        numeric_covariate("predictor.covariate", predictor.covariate, experiment)
        return
    assert isinstance(predictor, ModelPredictor)
    validate_model_predictor("predictor", predictor, spec, experiment, unit)


def validate_model_predictor(
    field: str,
    predictor: ModelPredictor,
    spec: ClaimBase,
    experiment: ExperimentSpec,
    unit: tuple[str, ...],
) -> None:
    """Registration-time checks of a model predictor's features and cv (`field` names it)."""
    features = predictor.features
    needs: list[tuple[str, str | None]] = []
    if features in ("pair_difference", "target"):
        needs.append(("target", target_key(experiment)))
    if features in ("pair_difference", "source"):
        needs.append(("source", source_key(experiment)))
    for role, key in needs:
        if key is None or key not in experiment.entities:
            raise ClaimRefused(
                f"{field}.features: {features!r} needs an entity-mapped roles.{role}; "
                + (
                    declared_by(experiment, role)
                    if key is None
                    else f"roles.{role} {key!r} has no entity kind"
                )
            )
        in_unit(f"{field}.features", [key], unit, experiment)
    if isinstance(features, tuple):
        if not features:
            raise ClaimRefused(f"{field}.features: the list of features is empty")
        for name in features:
            if "." in name:
                key = name.split(".", 1)[0]
                if key not in experiment.entities:
                    raise ClaimRefused(
                        f"{field}.features: {name!r}: {key!r} is not an entity-mapped unit key "
                        f"(entity keys: {sorted(experiment.entities)})"
                    )
                in_unit(f"{field}.features", [key], unit, experiment)
            elif name not in experiment.covariates:
                raise ClaimRefused(
                    f"{field}.features: {name!r} is neither a covariate nor 'key.feature' "
                    f"(covariates: {sorted(experiment.covariates)})"
                )
    _check_cv(f"{field}.cv", predictor.cv, spec, experiment, unit)


def _check_cv(
    field: str,
    cv: str | LeaveOneGroupOut | None,
    spec: ClaimBase,
    experiment: ExperimentSpec,
    unit: tuple[str, ...],
) -> None:
    if isinstance(cv, LeaveOneGroupOut):
        group = cv.leave_one_group_out
        label(f"{field}.leave_one_group_out", group, spec, experiment)
        in_unit(f"{field}.leave_one_group_out", [group], unit, experiment)


def claim_fit(spec: BeatsBaselineClaim) -> Fit | None:
    """How the claim's predictions are fitted; None for a covariate, which is read as it is."""
    if isinstance(spec.predictor, CovariatePredictor):
        return None
    return Fit(spec.predictor.model, spec.predictor.cv)


def claim_predictions(
    spec: BeatsBaselineClaim, frame: Frame, data: ClaimData, y: FloatArray
) -> Predictions:
    """Part 1: the claim's held-out predictions (n,) of y (n,) and their point metric."""
    if isinstance(spec.predictor, CovariatePredictor):
        values = covariate_predictions(spec.predictor, frame)
    else:
        values = model_predictions(
            spec.predictor,
            frame,
            data,
            y,
            spec.seed,
            source=source_key(data.experiment),
            target=target_key(data.experiment),
        )
    metric = point_correlation(values, y, spec.metric)
    return Predictions(spec.metric, values, metric, claim_fit(spec))


def claim_power(spec: BeatsBaselineClaim, frame: Frame, scheme: Resampling) -> PowerReport:
    """The minimum detectable correlation at the claim's n (the iid Pearson formula)."""
    return correlation_power(frame.n, spec.alpha)


def claim_cv(spec: BeatsBaselineClaim) -> str:
    """The claim's cross-validation as the verdict states it."""
    if isinstance(spec.predictor, CovariatePredictor):
        return "none: the covariate is read as it is"
    return cv_name(spec.predictor.cv)


def cross_validation_entry(spec: BeatsBaselineClaim) -> dict[str, str]:
    """tests["cross_validation"]: the claim's scheme, the baselines', and where the latter is from."""
    return {
        "claim": claim_cv(spec),
        "baselines": baseline_fit(spec).cv_name,
        "baselines_from": "baseline_cv" if spec.baseline_cv is not None else "the claim's cv",
    }


def _ci_text(ci: tuple[float, float]) -> str:
    if finite(ci[0]) is None or finite(ci[1]) is None:
        return "undefined"
    return interval(ci)


#: the range of a difference of two correlations (a t-type interval is clipped to it)
GAP_SUPPORT = (-2.0, 2.0)


def decide(
    spec: BeatsBaselineClaim,
    claim: Predictions,
    baselines: Sequence[Predictions],
    within: dict[str, Any],
    y: FloatArray,
    scheme: Resampling,
    report: Report,
) -> Evaluation:
    """Part 3: the claim against every competing baseline (an intersection-union test).

    Bootstraps, on one set of draws, corr(claim) - corr(b) for every
    competing baseline b (corr(claim) itself for the zero baseline) and the
    minimum over b within each draw, with p at the margin; each interval is
    the one `resampling.reported_interval` reports for the scheme. Passes iff
    the interval of the minimum lies above `margin` and, where within_class
    is required, the within-class interval lies above 0. The decisive
    interval's lower end is never above any single gap's (a percentile
    interval of the minimum never is; a t-type one could be, so it is
    lowered to theirs) and its p is at least every gap's. Fills each
    competing baseline's gap and gap interval into `report.baselines`.
    """
    assert claim.values is not None and claim.metric is not None
    competing = [b for b in baselines if b.competes and b.metric is not None]
    # max keeps the first of equal values: a real baseline wins a tie with zero
    strongest = max(competing, key=lambda b: b.metric or 0.0)
    report.strongest_baseline = strongest.name
    fitted = [b for b in competing if b.values is not None]
    unfitted = [b for b in competing if b.values is None]
    assert all(b.name == ZERO for b in unfitted)  # only the zero baseline has no predictions
    ordered = [*fitted, *unfitted]  # the order of the gaps
    predictions = claim.values
    matrix = np.array([b.values for b in fitted], dtype=np.float64).reshape(len(fitted), len(y))
    runs: list[CorrelationGapsResult] = []

    def run(resampled: ResamplingScheme, bootstrap: BootstrapOptions) -> BootstrapResult:
        gaps = bootstrap_correlation_gaps(
            predictions,
            matrix,
            y,
            resampled,
            kind=spec.metric,
            zero=bool(unfitted),
            options=bootstrap,
        )
        runs.append(gaps)  # [the claim's scheme, then the crossed one where there is one]
        return gaps.minimum

    minimum, reported = bootstrap_interval(
        spec,
        scheme,
        run,
        what=f"the minimum {spec.metric} gap over the competing baselines",
        support=GAP_SUPPORT,
        null=spec.margin,
    )
    crossed = runs[1] if len(runs) > 1 else None
    gaps = {
        b.name: reported_interval(
            runs[0].gaps[j],
            scheme,
            support=GAP_SUPPORT,
            crossed=None if crossed is None else crossed.gaps[j],
        )
        for j, b in enumerate(ordered)
    }
    estimates = {b.name: runs[0].gaps[j].estimate for j, b in enumerate(ordered)}
    lows = [finite(gap.ci[0]) for gap in gaps.values()]
    ps = [finite(gap.p) for gap in gaps.values()]
    decisive = replace(
        reported,
        ci=(min(reported.ci[0], *(v for v in lows if v is not None)), reported.ci[1]),
        p=max(reported.p, *(v for v in ps if v is not None)),
    )
    # the baseline that binds: the one whose own gap interval reaches lowest
    binding = min(ordered, key=lambda b: finite(gaps[b.name].ci[0]) or -math.inf)
    report.baselines = tuple(
        entry.model_copy(
            update={
                "gap": finite(estimates[entry.name]),
                "gap_ci": _finite_ci(gaps[entry.name].ci),
            }
        )
        if entry.name in gaps
        else entry
        for entry in report.baselines
    )
    report.estimate = minimum.estimate
    decisive.record(report)
    report.tests["intersection_union"] = {
        "competing": [b.name for b in ordered],
        "binding": binding.name,
        "p": {name: finite(gap.p) for name, gap in gaps.items()},
        "minimum_gap_ci": [finite(reported.ci[0]), finite(reported.ci[1])],
    }

    count = f"{len(ordered)} competing baseline{'s' if len(ordered) != 1 else ''}"
    head = (
        f"{spec.metric} {plain(claim.metric)} vs {strongest.name} {plain(strongest.metric or 0.0)}"
        f", the strongest of {count}: minimum gap {signed(minimum.estimate)}, "
        f"{level_text(spec.alpha)} CI {interval(decisive.ci)}"
    )
    bound = gaps[binding.name]
    binds = f"{binding.name} binds (gap {signed(estimates[binding.name])}, CI {_ci_text(bound.ci)})"
    if decisive.ci[0] <= spec.margin:
        return report.build(
            "fail", f"{head} does not lie above the margin {signed(spec.margin)}; {binds}"
        )
    within_ci = within["ci"]
    if "within_class" in spec.baselines and within_ci is not None and within_ci[0] <= 0.0:
        return report.build(
            "fail",
            f"{head} lies above the margin, but within {within['class']} the {spec.metric} "
            f"{plain(within['metric'])} has CI {interval(tuple(within_ci))} not above 0: the "
            "signal does not survive inside one class",
        )
    return report.build("pass", f"{head} lies above the margin {signed(spec.margin)}; {binds}")


def target_only_inputs(spec: BeatsBaselineClaim, frame: Frame, data: ClaimData) -> list[str] | None:
    """The claim's inputs when every one is the target's own information, else None.

    Applies where target_prior competes and some target has several units (pairs): then
    an input is the target's when it is a feature of the target's entity
    (``features: target``, ``target.*``) or a covariate constant within every target.
    On one unit per target every input is "the target's" and the rule does not apply.
    See docs/claims.md, "Same information".
    """
    key = target_key(data.experiment)
    if "target_prior" not in spec.baselines or key is None or key not in frame.unit:
        return None
    codes = frame.codes(key)
    if int(np.bincount(codes).max()) < 2:
        return None

    def constant_within_targets(covariate: str) -> bool:
        return len(set(zip(codes.tolist(), frame.keys(covariate), strict=True))) == len(
            set(codes.tolist())
        )

    predictor = spec.predictor
    if isinstance(predictor, CovariatePredictor):
        names: list[str] = [predictor.covariate]
    elif predictor.features == "target":
        return [f"{key}.*"]
    elif isinstance(predictor.features, str):
        return None  # pair_difference and source carry the source
    else:
        names = list(predictor.features)
    for name in names:
        if "." in name:
            if name.split(".", 1)[0] != key:
                return None
        elif not constant_within_targets(name):
            return None
    return names


def _same_information(
    spec: BeatsBaselineClaim, inputs: list[str] | None, evaluation: Evaluation
) -> Evaluation:
    """A pass whose inputs are all the target's becomes a fail (docs/claims.md, "Same
    information"); every verdict states the check in ``tests["same_information"]``."""
    tests = dict(evaluation.tests)
    tests["same_information"] = {
        "target_only": inputs is not None,
        "inputs": inputs,
        "verdict_without_rule": evaluation.verdict,
    }
    update: dict[str, Any] = {"tests": tests}
    if inputs is not None and evaluation.verdict == "pass":
        update["verdict"] = "fail"
        update["reason"] = (
            f"the claim's inputs {inputs} are all the target's own information, which the "
            "target prior stands for: it carries nothing beyond the target, so it cannot beat "
            f"that baseline (a fitted prior loses to them only by its fitting noise); as "
            f"evaluated: {evaluation.reason}"
        )
    return evaluation.model_copy(update=update)


def _finite_ci(ci: tuple[float, float]) -> tuple[float, float] | None:
    low, high = finite(ci[0]), finite(ci[1])
    return None if low is None or high is None else (low, high)


def evaluate(spec: BeatsBaselineClaim, data: ClaimData, report: Report) -> Evaluation:
    frame = build_frame(spec, data)
    report.n_units, report.n_rows = frame.n, frame.total_rows
    y = frame.numeric(spec.outcome)
    scheme = resampling(spec, frame, minimum=MIN_CORRELATION_UNITS, what="a correlation")
    scheme.record(report)
    report.power = claim_power(spec, frame, scheme)
    if float(y.min()) == float(y.max()):
        raise Inconclusive(f"{spec.outcome} is constant over the {frame.n} units: no correlation")

    claim = claim_predictions(spec, frame, data, y)
    report.metric = metric_value(spec.metric, claim.metric)
    if claim.metric is None or claim.values is None:
        raise Inconclusive("the claim's predictions are constant: its correlation is undefined")

    standard = standard_baselines(spec, frame, data, y)
    within = within_class(spec, frame, data, claim.values, y)
    report.tests["within_class"] = within
    zero = zero_baseline()
    report.tests["cross_validation"] = cross_validation_entry(spec)
    report.baselines = (
        *(b.result() for b in standard),
        within_class_result(spec, within),
        zero.result(),
    )
    report.warnings = (*report.warnings, *skipped_warnings(spec, standard, within))
    nothing = nothing_applies(spec, standard)
    if nothing is not None:
        raise Inconclusive(nothing)
    inputs = target_only_inputs(spec, frame, data)
    evaluation = decide(spec, claim, [*standard, zero], within, y, scheme, report)
    return _same_information(spec, inputs, evaluation)
