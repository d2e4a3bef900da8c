"""`overdispersion`: do units within a group differ beyond binomial evaluation noise?

On the collapsed units (pooled proportion, summed trials): the chi-square
overdispersion test within `group_by` groups. Passes iff p < alpha. The
metric is the variance ratio chi2 / df; there is no interval. Units with 0
trials carry no information and are left out (counted in the test entry).
"""

from __future__ import annotations

import numpy as np

from gate_service.stats import overdispersion_test
from schemas import ExperimentSpec
from schemas.claims import OverdispersionClaim

from .base import (
    ClaimData,
    ClaimRefused,
    Evaluation,
    Inconclusive,
    Report,
    finite,
    metric_value,
    p_text,
    plain,
)
from .checks import in_unit, label, measure
from .frame import build_frame

#: the unit table is enough (see `registry.ClaimKind`)
NEEDS_ROWS = False


def validate(spec: OverdispersionClaim, experiment: ExperimentSpec, unit: tuple[str, ...]) -> None:
    """Registration-time checks: a proportion with trials, grouped by a key of the unit."""
    measure("outcome", spec.outcome, experiment)
    outcome = experiment.measures[spec.outcome]
    if outcome.type != "proportion" or outcome.trials is None:
        raise ClaimRefused(
            f"outcome: overdispersion needs a proportion with trials; {spec.outcome!r} is a "
            f"{outcome.type}" + ("" if outcome.type != "proportion" else " without trials")
        )
    label("group_by", spec.group_by, spec, experiment)
    in_unit("group_by", [spec.group_by], unit, experiment)


def evaluate(spec: OverdispersionClaim, data: ClaimData, report: Report) -> Evaluation:
    frame = build_frame(spec, data)
    trials_name = data.experiment.measures[spec.outcome].trials
    assert trials_name is not None
    trials = frame.numeric(trials_name)
    keep = trials > 0
    used = frame.subset(keep)
    report.n_units, report.n_rows = used.n, used.total_rows
    if used.n < 2:
        raise Inconclusive(
            f"{used.n} unit(s) with trials: the overdispersion test needs at least 2"
        )
    groups = np.array(used.keys(spec.group_by), dtype=object)
    result = overdispersion_test(used.numeric(spec.outcome), groups, trials[keep])
    report.tests["overdispersion"] = {
        "chi2": result.chi2,
        "df": result.df,
        "ratio": finite(result.ratio),
        "p": finite(result.p),
        "n_groups": result.n_groups,
        "n_excluded": result.n_excluded,
        "n_without_trials": int(np.count_nonzero(~keep)),
        "per_group": [
            {
                "group": str(g.group),
                "k": g.k,
                "mean": g.mean,
                "chi2": g.chi2,
                "df": g.df,
                "ratio": finite(g.ratio),
                "excluded": g.excluded,
            }
            for g in result.per_group
        ],
    }
    if result.df == 0 or finite(result.p) is None:
        raise Inconclusive(
            f"no degrees of freedom: every {spec.group_by} group has a single unit or a pooled "
            "proportion of 0 or 1; the test needs groups of at least 2 units"
        )
    report.metric = metric_value("variance_ratio", result.ratio)
    report.estimate = result.ratio
    head = (
        f"variance ratio {plain(result.ratio)} against binomial noise "
        f"(chi2 = {result.chi2:.1f}, df = {result.df}, {p_text(result.p)})"
    )
    if result.p < spec.alpha:
        return report.build(
            "pass",
            f"{head}: {spec.outcome} varies within {spec.group_by} "
            f"beyond evaluation noise (p < {spec.alpha:g})",
        )
    return report.build("fail", f"{head}: no overdispersion at alpha = {spec.alpha:g}")
