"""`beats_baseline`: does a predictor beat the strongest trivial baseline?

The claim's predictor and every standard baseline are fitted once (with the
claim's cross-validation) and held fixed; the bootstrap resamples only the
evaluation: corr(claim, y) - corr(strongest baseline, y) on the same draws.
Passes iff that interval lies above `margin`.

`evaluate` runs three parts, each its own function:
1. `claim_predictions`: the claim's held-out predictions and their metric;
2. `baselines.standard_baselines` / `zero_baseline` / `within_class`: the
   predictions and values it is compared with (see `baselines` for the
   choices);
3. `decide`: the decision over the competing baselines, its interval and
   the verdict's reason.
The claim's power is `claim_power` (the design's minimum detectable
correlation).

The strongest competing baseline is the one with the best point metric
(`zero_correlation` when every computed baseline scores at most 0 or none
applies; a real baseline wins a tie with zero). If "within_class" is listed
in `spec.baselines`, an interval of the within-class correlation not wholly
above 0 makes the claim fail.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from gate_service.stats import bootstrap_correlation, bootstrap_correlation_difference
from schemas import ExperimentSpec
from schemas.claims import BeatsBaselineClaim, CovariatePredictor, LeaveOneGroupOut, ModelPredictor
from schemas.verdicts import PowerReport

from .base import (
    ClaimData,
    ClaimRefused,
    Evaluation,
    Inconclusive,
    Report,
    interval,
    level_text,
    metric_value,
    plain,
    signed,
)
from .baselines import (
    Fit,
    Predictions,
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
    bootstrap_entry,
    checked,
    correlation_power,
    options,
    point_correlation,
    resampling,
)

#: the unit table is enough (see `registry.ClaimKind`)
NEEDS_ROWS = False


def validate(spec: BeatsBaselineClaim, experiment: ExperimentSpec, unit: tuple[str, ...]) -> None:
    """Registration-time checks of the outcome and the predictor's features and cv."""
    measure("outcome", spec.outcome, experiment)
    predictor = spec.predictor
    if isinstance(predictor, CovariatePredictor):
        numeric_covariate("predictor.covariate", predictor.covariate, experiment)
        return
    assert isinstance(predictor, ModelPredictor)
    features = predictor.features
    needs: list[tuple[str, str | None]] = []
    if features in ("pair_difference", "target"):
        needs.append(("target", target_key(experiment)))
    if features in ("pair_difference", "source"):
        needs.append(("source", source_key(experiment)))
    for role, key in needs:
        if key is None or key not in experiment.entities:
            raise ClaimRefused(
                f"predictor.features: {features!r} needs an entity-mapped {role} unit key; "
                f"{experiment.name!r} maps {sorted(experiment.entities)}"
            )
        in_unit("predictor.features", [key], unit, experiment)
    if isinstance(features, tuple):
        if not features:
            raise ClaimRefused("predictor.features: the list of features is empty")
        for name in features:
            if "." in name:
                key = name.split(".", 1)[0]
                if key not in experiment.entities:
                    raise ClaimRefused(
                        f"predictor.features: {name!r}: {key!r} is not an entity-mapped unit key "
                        f"(entity keys: {sorted(experiment.entities)})"
                    )
                in_unit("predictor.features", [key], unit, experiment)
            elif name not in experiment.covariates:
                raise ClaimRefused(
                    f"predictor.features: {name!r} is neither a covariate nor 'key.feature' "
                    f"(covariates: {sorted(experiment.covariates)})"
                )
    if isinstance(predictor.cv, LeaveOneGroupOut):
        group = predictor.cv.leave_one_group_out
        label("predictor.cv.leave_one_group_out", group, spec, experiment)
        in_unit("predictor.cv.leave_one_group_out", [group], unit, experiment)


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


def decide(
    spec: BeatsBaselineClaim,
    claim: Predictions,
    baselines: Sequence[Predictions],
    within: dict[str, Any],
    y: FloatArray,
    scheme: Resampling,
    report: Report,
) -> Evaluation:
    """Part 3: the claim against the strongest of the competing `baselines`.

    Bootstraps corr(claim) - corr(strongest) (corr(claim) itself against the
    zero baseline) with p_boot at the margin; passes iff its interval lies
    above `margin` and, where within_class is required, the within-class
    interval lies above 0.
    """
    assert claim.values is not None and claim.metric is not None
    competing = [b for b in baselines if b.competes and b.metric is not None]
    # max keeps the first of equal values: a real baseline wins a tie with zero
    strongest = max(competing, key=lambda b: b.metric or 0.0)
    report.strongest_baseline = strongest.name
    bootstrap = options(spec, null=spec.margin)
    if strongest.values is not None:
        result = bootstrap_correlation_difference(
            claim.values, strongest.values, y, scheme.scheme, kind=spec.metric, options=bootstrap
        )
        what = f"the {spec.metric} difference"
    else:
        result = bootstrap_correlation(
            claim.values, y, scheme.scheme, kind=spec.metric, options=bootstrap
        )
        what = f"the claim's {spec.metric}"
    checked(result, what)
    report.tests["bootstrap"] = bootstrap_entry(result)
    report.estimate, report.ci, report.p_boot = result.estimate, result.ci, result.p_boot

    head = (
        f"{spec.metric} {plain(claim.metric)} vs {strongest.name} {plain(strongest.metric or 0.0)}"
        f": difference {signed(result.estimate)}, {level_text(spec.alpha)} CI "
        f"{interval(result.ci)}"
    )
    if result.ci[0] <= spec.margin:
        return report.build("fail", f"{head} does not lie above the margin {signed(spec.margin)}")
    within_ci = within["ci"]
    if "within_class" in spec.baselines and within_ci is not None and within_ci[0] <= 0.0:
        return report.build(
            "fail",
            f"{head} lies above the margin, but within {within['class']} the {spec.metric} "
            f"{plain(within['metric'])} has CI {interval(tuple(within_ci))} not above 0: the "
            "signal does not survive inside one class",
        )
    return report.build("pass", f"{head} lies above the margin {signed(spec.margin)}")


def evaluate(spec: BeatsBaselineClaim, data: ClaimData, report: Report) -> Evaluation:
    frame = build_frame(spec, data)
    report.n_units, report.n_rows = frame.n, frame.total_rows
    y = frame.numeric(spec.outcome)
    scheme = resampling(spec, frame, minimum=MIN_CORRELATION_UNITS, what="a correlation")
    report.n_clusters, report.bootstrap = scheme.n_clusters, scheme.report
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
    report.baselines = (
        *(b.result() for b in standard),
        within_class_result(spec, within),
        zero.result(),
    )
    return decide(spec, claim, [*standard, zero], within, y, scheme, report)
