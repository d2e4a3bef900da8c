"""The `morphology_varies` guard: does the body demonstrably matter on this task?

The measure `requires_measure` (default ``success_scratch``) must differ
across targets, on the experiment's own units after `where`:
- a proportion with trials: the chi-square homogeneity test of the pooled
  successes / trials per target (`proportion_homogeneity_test`);
- anything else: one-way ANOVA over the units grouped by target; when every
  target has a single unit, over the raw replicate rows instead.
p >= alpha (or an undefined test) makes a pass/fail claim inconclusive.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gate_service.stats import HomogeneityResult, one_way_anova, proportion_homogeneity_test
from schemas.claims import ClaimBase

from .base import ClaimData, finite, level_text, p_text, plain
from .frame import base_frame, row_frame
from .names import scratch_measure, target_key


def _entry(result: HomogeneityResult | None, measure: str, key: str) -> dict[str, Any]:
    if result is None:
        return {"statistic": None, "df": None, "p": None, "measure": measure, "by": key}
    entry: dict[str, Any] = {
        "statistic": finite(result.statistic),
        "df": int(result.df),
        "p": finite(result.p),
        "measure": measure,
        "by": key,
        "method": result.method,
        "n_groups": int(result.n_groups),
    }
    if result.df_denominator is not None:
        entry["df_denominator"] = int(result.df_denominator)
    return entry


def _one_run_per_shared_group(
    values: np.ndarray, groups: np.ndarray, trials: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Keep one unit of a group whose units all report the same (proportion, trials).

    A pairwise design evaluates each target's scratch policy once and shares that
    result across all of the target's pairs; pooling its trials once per pair would
    count the same episodes 28 times and make the test anti-conservative.
    """
    keep = np.ones(values.shape[0], dtype=bool)
    for group in sorted(set(groups.tolist()), key=str):
        members = np.flatnonzero(groups == group)
        if members.size > 1 and len({(values[i], trials[i]) for i in members}) == 1:
            keep[members[1:]] = False
    return values[keep], groups[keep], trials[keep]


def morphology_varies(spec: ClaimBase, data: ClaimData) -> tuple[dict[str, Any], str | None]:
    """The guard's test entry and, when it fails, the reason (None when it holds)."""
    experiment = data.experiment
    key = target_key(experiment)
    measure = scratch_measure(spec, experiment)
    assert key is not None, "validate_against_experiment checks the target key"
    assert measure is not None, "validate_against_experiment checks the measure"
    frame = base_frame(spec, data)
    if frame.n == 0:
        return _entry(None, measure, key), "morphology_varies: no units to test"
    groups = np.array(frame.keys(key), dtype=object)
    n_groups = len(set(groups.tolist()))
    if n_groups < 2:
        return _entry(None, measure, key), (
            f"morphology_varies: {n_groups} {key} only; showing that {measure} differs across "
            f"{key}s needs at least 2"
        )
    spec_measure = experiment.measures[measure]
    values = frame.measures[measure]
    result: HomogeneityResult
    if spec_measure.type == "proportion" and spec_measure.trials is not None:
        trials = frame.measures[spec_measure.trials]
        keep = trials > 0
        if int(np.count_nonzero(keep)) < 2 or len(set(groups[keep].tolist())) < 2:
            return _entry(None, measure, key), f"morphology_varies: {measure} has no trials"
        values, groups, trials = _one_run_per_shared_group(values[keep], groups[keep], trials[keep])
        result = proportion_homogeneity_test(values, groups, trials)
    else:
        source = frame
        if frame.n <= n_groups:
            rows = row_frame(spec, data)
            if rows is None or rows.n <= n_groups:
                return _entry(None, measure, key), (
                    f"morphology_varies: one unit per {key} and no replicates; ANOVA of "
                    f"{measure} needs more values than {key}s"
                )
            source = rows
        anova = one_way_anova(source.measures[measure], np.array(source.keys(key), dtype=object))
        result = HomogeneityResult(
            anova.statistic, anova.df_between, anova.df_within, anova.p, "anova", anova.n_groups
        )
    entry = _entry(result, measure, key)
    p = finite(result.p)
    if p is None:
        return entry, f"morphology_varies: {measure} is constant, so the body cannot matter"
    if p >= spec.alpha:
        stat = finite(result.statistic)
        name = "chi2" if result.method == "chi2" else "F"
        stat_text = f"{name} = {plain(stat)}, " if stat is not None else ""
        return entry, (
            f"morphology_varies: {measure} does not differ across {key}s "
            f"({stat_text}df = {result.df}, {p_text(p)} >= {spec.alpha:g}); the task does "
            f"not show that the body matters at {level_text(spec.alpha)} confidence"
        )
    return entry, None
