"""`association`: is there any association between x and the outcome (a "pairwise law")?

Passes iff the two-sided (1 - alpha) interval of the correlation lies
wholly on the stated side of 0 (`nonzero`: excludes 0): the bootstrap's, or
for a cluster scheme the cluster t interval (and on a crossed design the
wider of it and the crossed bootstrap's; `resampling.reported_interval`).

With `residualize: [key1, key2]` the outcome is first replaced by its
residual after the additive main effects of the two keys (a two-way
least-squares fit, `stats.two_way_residuals`, on the claim's units after
`where`). The fit is made once on all units and held fixed: the bootstrap
resamples only the correlation of x with the fixed residuals, as the paper
holds fitted models fixed; `tests["residualize"]` says so.
"""

from __future__ import annotations

from gate_service.stats import bootstrap_correlation, two_way_residuals
from schemas import ExperimentSpec
from schemas.claims import AssociationClaim

from .base import (
    ClaimData,
    ClaimRefused,
    Evaluation,
    Inconclusive,
    Report,
    interval,
    level_text,
    metric_value,
    signed,
)
from .checks import in_unit, label, measure, numeric_covariate
from .frame import build_frame
from .resampling import (
    MIN_CORRELATION_UNITS,
    bootstrap_interval,
    correlation_power,
    resampling,
)

#: the unit table is enough (see `registry.ClaimKind`)
NEEDS_ROWS = False
_SIDE = {"positive": "above 0", "negative": "below 0", "nonzero": "excludes 0"}


def validate(spec: AssociationClaim, experiment: ExperimentSpec, unit: tuple[str, ...]) -> None:
    """Registration-time checks of the fields of an association claim."""
    measure("outcome", spec.outcome, experiment)
    if spec.x.covariate is not None:
        numeric_covariate("x.covariate", spec.x.covariate, experiment)
    if spec.x.measure is not None:
        measure("x.measure", spec.x.measure, experiment)
        if spec.x.measure == spec.outcome:
            raise ClaimRefused("x.measure: x and outcome are the same measure")
    if spec.residualize is not None:
        first, second = spec.residualize
        if first == second:
            raise ClaimRefused(f"residualize: the two keys are the same ({first!r})")
        for name in spec.residualize:
            if experiment.covariates.get(name) == "real":
                raise ClaimRefused(f"residualize: covariate {name!r} is real, not a factor")
            label("residualize", name, spec, experiment)
        in_unit("residualize", spec.residualize, unit, experiment)


def evaluate(spec: AssociationClaim, data: ClaimData, report: Report) -> Evaluation:
    frame = build_frame(spec, data)
    report.n_units, report.n_rows = frame.n, frame.total_rows
    x_name = spec.x.covariate if spec.x.covariate is not None else spec.x.measure
    assert x_name is not None
    y = frame.numeric(spec.outcome)
    x = frame.numeric(x_name)
    scheme = resampling(spec, frame, minimum=MIN_CORRELATION_UNITS, what="a correlation")
    scheme.record(report)
    report.power = correlation_power(frame.n, spec.alpha)
    y_name = spec.outcome
    if spec.residualize is not None:
        first, second = spec.residualize
        fit = two_way_residuals(y, frame.codes(first), frame.codes(second))
        y, y_name = fit.residuals, f"residual {spec.outcome}"
        report.tests["residualize"] = {
            "keys": [first, second],
            "model": f"{spec.outcome} ~ 1 + {first} + {second} (additive, least squares)",
            "n_parameters": fit.n_parameters,
            "r_squared": fit.r_squared,
            "held_fixed": True,
            "note": "fitted once on all units and held fixed under the bootstrap; only "
            "the correlation of x with the residual is resampled",
        }
    for name, values in ((y_name, y), (x_name, x)):
        if float(values.min()) == float(values.max()):
            raise Inconclusive(f"{name} is constant over the {frame.n} units: no correlation")
    result, reported = bootstrap_interval(
        spec,
        scheme,
        lambda resampled, bootstrap: bootstrap_correlation(
            x, y, resampled, kind=spec.metric, options=bootstrap
        ),
        what=f"the {spec.metric} correlation",
        support=(-1.0, 1.0),
    )
    report.metric = metric_value(spec.metric, result.estimate)
    report.estimate = result.estimate
    reported.record(report)
    low, high = reported.ci
    holds = {
        "positive": low > 0.0,
        "negative": high < 0.0,
        "nonzero": low > 0.0 or high < 0.0,
    }[spec.direction]
    side = _SIDE[spec.direction]
    head = (
        f"{spec.metric}({x_name}, {y_name}) {signed(result.estimate)}, "
        f"{level_text(spec.alpha)} CI {interval(reported.ci)}"
    )
    if holds:
        return report.build(
            "pass", f"{head} lies {side}" if spec.direction != "nonzero" else f"{head} excludes 0"
        )
    if spec.direction == "nonzero":
        return report.build("fail", f"{head} includes 0")
    return report.build("fail", f"{head} does not lie wholly {side}")
