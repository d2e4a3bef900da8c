"""`flatness`: is a curve over an ordered factor a law rather than a ceiling?

Curves are the units' groups by `curve_by`, ordered by the numeric `x`
(several units at one x within a curve are averaged). A curve is flat if
its range of y is below `flat_range`. Within each curve, Spearman(x, y); a
constant curve counts as 0 (said so in its entry). Passes iff at most
`allowance` of the curves are flat and the interval (over curves, iid) of
the mean within-curve Spearman lies above 0: the t interval over the
curves' Spearmans below 60 curves (clipped to [-1, 1]; bootstrap
percentile intervals of a mean under-cover there, see
`resampling.reported_interval`), the bootstrap's above.

Minimums: `MIN_CURVES` (5) curves, each with at least `MIN_POINTS` (3)
distinct x values.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import stats

from gate_service.stats import bootstrap_mean
from schemas import ExperimentSpec
from schemas.claims import FlatnessClaim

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
from .checks import in_unit, label, measure
from .frame import Frame, build_frame
from .resampling import MIN_CURVES, bootstrap_interval, resampling

#: the unit table is enough (see `registry.ClaimKind`)
NEEDS_ROWS = False
MIN_POINTS = 3


def validate(spec: FlatnessClaim, experiment: ExperimentSpec, unit: tuple[str, ...]) -> None:
    """Registration-time checks: an outcome, a numeric x, curves within the unit, iid."""
    measure("outcome", spec.outcome, experiment)
    label("x", spec.x, spec, experiment)
    label("curve_by", spec.curve_by, spec, experiment)
    in_unit("curve_by", [spec.curve_by], unit, experiment)
    in_unit("x", [spec.x], unit, experiment)
    if spec.x == spec.curve_by:
        raise ClaimRefused("curve_by: must differ from x")
    if experiment.covariates.get(spec.x) == "category":
        raise ClaimRefused(f"x: covariate {spec.x!r} is a category, not an ordered number")
    if spec.bootstrap.scheme not in (None, "iid"):
        raise ClaimRefused(
            "bootstrap.scheme: a flatness claim resamples whole curves iid; "
            f"scheme {spec.bootstrap.scheme!r} is not supported"
        )


def _curves(spec: FlatnessClaim, frame: Frame) -> tuple[list[dict[str, Any]], list[int]]:
    names = frame.keys(spec.curve_by)
    x = frame.numeric(spec.x)
    y = frame.numeric(spec.outcome)
    members: dict[str, list[int]] = {}
    for i, name in enumerate(names):
        members.setdefault(name, []).append(i)
    curves, rows = [], []
    for name in sorted(members):
        index = members[name]
        xs = sorted(set(float(x[i]) for i in index))
        ys = [float(np.mean([y[i] for i in index if float(x[i]) == v])) for v in xs]
        entry: dict[str, Any] = {"curve": name, "x": xs, "y": ys, "n_points": len(xs)}
        if len(xs) >= MIN_POINTS:
            span = max(ys) - min(ys)
            entry["range"] = span
            entry["flat"] = bool(span < spec.flat_range)
            if span == 0.0:
                entry["spearman"] = 0.0
                entry["note"] = "constant curve: Spearman taken as 0"
            else:
                entry["spearman"] = float(stats.spearmanr(xs, ys).statistic)
        curves.append(entry)
        rows.append(int(frame.n_rows[index].sum()))
    return curves, rows


def evaluate(spec: FlatnessClaim, data: ClaimData, report: Report) -> Evaluation:
    frame = build_frame(spec, data)
    curves, rows = _curves(spec, frame)
    report.n_units, report.n_rows = len(curves), sum(rows)
    short = [c["curve"] for c in curves if c["n_points"] < MIN_POINTS]
    n_flat = sum(1 for c in curves if c.get("flat"))
    fraction = n_flat / len(curves) if curves else 0.0
    report.tests["flatness"] = {
        "n_curves": len(curves),
        "n_flat": n_flat,
        "fraction_flat": fraction,
        "allowance": spec.allowance,
        "flat_range": spec.flat_range,
        "per_curve": curves,
    }
    if len(curves) < MIN_CURVES:
        raise Inconclusive(
            f"{len(curves)} curve{'s' if len(curves) != 1 else ''}: a flatness claim needs at "
            f"least {MIN_CURVES}"
        )
    if short:
        raise Inconclusive(
            f"{len(short)} curve(s) have fewer than {MIN_POINTS} distinct {spec.x} values "
            f"({', '.join(short[:5])}); every curve needs at least {MIN_POINTS}"
        )
    rho = np.array([c["spearman"] for c in curves], dtype=np.float64)
    curve_frame = Frame(
        unit=(spec.curve_by,),
        labels=tuple({spec.curve_by: c["curve"]} for c in curves),
        measures={"spearman": rho},
        n_rows=np.array(rows, dtype=np.int64),
        experiment=frame.experiment,
    )
    scheme = resampling(spec, curve_frame, minimum=MIN_CURVES, what="a flatness claim", iid=True)
    scheme.record(report)
    mean = float(rho.mean())
    report.metric = metric_value("mean_within_curve_spearman", mean)
    _, reported = bootstrap_interval(
        spec,
        scheme,
        lambda resampled, bootstrap: bootstrap_mean(rho, resampled, options=bootstrap),
        what="the mean within-curve Spearman",
        mean_of=rho,
        support=(-1.0, 1.0),
    )
    reported.record(report)
    report.estimate = mean
    flat_text = (
        f"{n_flat} of {len(curves)} curves flat (range < {spec.flat_range:g}; "
        f"allowance {plain(spec.allowance)})"
    )
    rho_text = (
        f"mean within-curve Spearman {signed(mean)}, {level_text(spec.alpha)} CI "
        f"{interval(reported.ci)}"
    )
    too_flat = fraction > spec.allowance + 1e-12
    rises = reported.ci[0] > 0.0
    if too_flat:
        return report.build("fail", f"{flat_text} exceeds the allowance; {rho_text}")
    if not rises:
        return report.build("fail", f"{flat_text}; {rho_text} does not lie above 0")
    return report.build("pass", f"{flat_text}; {rho_text} lies above 0")
