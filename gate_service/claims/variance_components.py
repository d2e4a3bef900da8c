"""`variance_components`: descriptive shares of the outcome's variance.

The two-way decomposition (sequential, `factors[0]` first) on the collapsed
units: shares of factors[0], factors[1], and the remainder (interaction plus
noise with one value per cell). With raw rows that have replicates, also a
one-way ANOVA of the outcome over units (does the pair-level signal exceed
seed noise?). The verdict is always "descriptive".
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gate_service.stats import one_way_anova, two_way_variance_decomposition
from schemas import ExperimentSpec
from schemas.claims import VarianceComponentsClaim

from .base import ClaimData, ClaimRefused, Evaluation, Report, finite, metric_value, p_text
from .checks import in_unit, label, measure
from .frame import build_frame, row_frame

#: the one-way ANOVA over replicates reads the raw rows (see `registry.ClaimKind`)
NEEDS_ROWS = True


def validate(
    spec: VarianceComponentsClaim, experiment: ExperimentSpec, unit: tuple[str, ...]
) -> None:
    """Registration-time checks: an outcome and two distinct factors of the unit."""
    measure("outcome", spec.outcome, experiment)
    a, b = spec.factors
    if a == b:
        raise ClaimRefused(f"factors: the two factors must differ, got [{a!r}, {b!r}]")
    for name in spec.factors:
        label("factors", name, spec, experiment)
    in_unit("factors", spec.factors, unit, experiment)


def _percent(share: float | None) -> str:
    return "undefined" if share is None else f"{100.0 * share:.1f}%"


def _anova(
    spec: VarianceComponentsClaim, data: ClaimData, unit: tuple[str, ...]
) -> dict[str, Any] | None:
    rows = row_frame(spec, data)
    if rows is None or data.experiment.replicate_key is None:
        return None
    groups = np.array(
        ["\x1f".join(k) for k in zip(*(rows.keys(u) for u in unit), strict=True)], dtype=object
    )
    n_groups = len(set(groups.tolist()))
    if n_groups < 2 or rows.n <= n_groups:
        return {
            "F": None,
            "df": None,
            "p": None,
            "note": "needs at least 2 units and more rows than units (replicates)",
        }
    result = one_way_anova(rows.numeric(spec.outcome), groups)
    return {
        "F": finite(result.statistic),
        "df": [result.df_between, result.df_within],
        "p": finite(result.p),
    }


def evaluate(spec: VarianceComponentsClaim, data: ClaimData, report: Report) -> Evaluation:
    frame = build_frame(spec, data)
    report.n_units, report.n_rows = frame.n, frame.total_rows
    first, second = spec.factors
    anova = _anova(spec, data, frame.unit) if frame.n else None
    if anova is not None:
        report.tests["anova"] = anova
    a, b = frame.keys(first), frame.keys(second)
    if frame.n < 3 or len(set(a)) < 2 or len(set(b)) < 2:
        return report.build(
            "descriptive",
            f"{frame.n} units with {len(set(a))} {first} and {len(set(b))} {second} levels: a "
            "two-way decomposition needs at least 2 levels of each and 3 units",
        )
    result = two_way_variance_decomposition(
        frame.numeric(spec.outcome), np.array(a, dtype=object), np.array(b, dtype=object)
    )
    shares = {
        first: finite(result.share_target),
        second: finite(result.share_source),
        "interaction": finite(result.share_interaction),
        "residual": finite(result.share_residual),
    }
    report.tests["variance_components"] = {
        "order": [first, second],
        "shares": shares,
        "ss": {
            first: result.ss_target,
            second: result.ss_source,
            "interaction": result.ss_interaction,
            "residual": result.ss_residual,
            "total": result.ss_total,
        },
        "df": {
            first: result.df_target,
            second: result.df_source,
            "interaction": result.df_interaction,
            "residual": result.df_residual,
        },
        "levels": {first: result.n_targets, second: result.n_sources},
        "n_cells": result.n_cells,
        "complete": result.complete,
        "balanced": result.balanced,
        "replicated": result.replicated,
    }
    report.metric = metric_value(f"share_{first}", shares[first])
    report.estimate = shares[first]
    if result.ss_total <= 0.0:
        return report.build(
            "descriptive",
            f"{spec.outcome} is constant over the {frame.n} units: no variance to decompose",
        )
    rest = (
        "interaction + noise"
        if shares["interaction"] is None
        else f"interaction {_percent(shares['interaction'])}, residual"
    )
    reason = (
        f"{first} explains {_percent(shares[first])}, {second} "
        f"{_percent(shares[second])}, {rest} {_percent(shares['residual'])} of "
        f"{spec.outcome} variance over {frame.n} units"
    )
    if anova is not None and anova.get("p") is not None:
        reason += (
            f"; unit-level signal over replicates F = {anova['F']:.2f}, {p_text(anova['p'])}"
            if anova.get("F") is not None
            else f"; ANOVA {p_text(anova['p'])}"
        )
    return report.build("descriptive", reason)
