"""`association`: is there any association between x and the outcome (a "pairwise law")?

Passes iff the two-sided (1 - alpha) bootstrap interval of the correlation
lies wholly on the stated side of 0 (`nonzero`: excludes 0).
"""

from __future__ import annotations

from gate_service.stats import bootstrap_correlation
from schemas.claims import AssociationClaim

from .base import (
    ClaimData,
    Evaluation,
    Inconclusive,
    Report,
    interval,
    level_text,
    metric_value,
    signed,
)
from .frame import build_frame
from .resampling import (
    MIN_CORRELATION_UNITS,
    bootstrap_entry,
    checked,
    correlation_power,
    resampling,
    rng,
)

_SIDE = {"positive": "above 0", "negative": "below 0", "nonzero": "excludes 0"}


def evaluate(spec: AssociationClaim, data: ClaimData, report: Report) -> Evaluation:
    frame = build_frame(spec, data)
    report.n_units, report.n_rows = frame.n, frame.total_rows
    x_name = spec.x.covariate if spec.x.covariate is not None else spec.x.measure
    assert x_name is not None
    y = frame.numeric(spec.outcome)
    x = frame.numeric(x_name)
    scheme = resampling(spec, frame, minimum=MIN_CORRELATION_UNITS, what="a correlation")
    report.n_clusters, report.bootstrap = scheme.n_clusters, scheme.report
    report.power = correlation_power(frame.n, spec.alpha)
    for name, values in ((spec.outcome, y), (x_name, x)):
        if float(values.min()) == float(values.max()):
            raise Inconclusive(f"{name} is constant over the {frame.n} units: no correlation")
    result = checked(
        bootstrap_correlation(
            x,
            y,
            scheme.scheme,
            kind=spec.metric,
            n_boot=spec.n_boot,
            rng=rng(spec),
            method=spec.bootstrap.interval,
            level=1.0 - spec.alpha,
        ),
        f"the {spec.metric} correlation",
    )
    report.metric = metric_value(spec.metric, result.estimate)
    report.estimate, report.ci, report.p_boot = result.estimate, result.ci, result.p_boot
    report.tests["bootstrap"] = bootstrap_entry(result)
    low, high = result.ci
    holds = {
        "positive": low > 0.0,
        "negative": high < 0.0,
        "nonzero": low > 0.0 or high < 0.0,
    }[spec.direction]
    side = _SIDE[spec.direction]
    head = (
        f"{spec.metric}({x_name}, {spec.outcome}) {signed(result.estimate)}, "
        f"{level_text(spec.alpha)} CI {interval(result.ci)}"
    )
    if holds:
        return report.build(
            "pass", f"{head} lies {side}" if spec.direction != "nonzero" else f"{head} excludes 0"
        )
    if spec.direction == "nonzero":
        return report.build("fail", f"{head} includes 0")
    return report.build("fail", f"{head} does not lie wholly {side}")
