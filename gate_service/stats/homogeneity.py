"""Homogeneity across groups: the `morphology_varies` guard.

Do the values of a measure differ across groups (e.g. from-scratch success
across targets)? Two tests, chosen by the kind of measure:

- proportions with trials: Pearson chi-square test of homogeneity of the
  k x 2 table of pooled successes (sum_i p_i m_i) and failures per group,
  df = k - 1 (equal to `scipy.stats.chi2_contingency(table, correction=False)`).
  When every trial succeeded or every trial failed the expected counts of
  one column are 0 and the groups are trivially homogeneous: statistic 0,
  p = 1 (scipy raises instead).
- reals with replicates: one-way ANOVA F across groups (`one_way_anova`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from .validation import as_float_vector, as_group_labels, as_trials
from .variance import one_way_anova

HomogeneityMethod = Literal["chi2", "anova"]


@dataclass(frozen=True)
class HomogeneityResult:
    """A test that a measure is the same in every group.

    Attributes:
        statistic: chi-square (method "chi2") or F (method "anova").
        df: k - 1.
        df_denominator: n - k for "anova", None for "chi2".
        p: the p-value; small means the groups differ.
        method: "chi2" | "anova".
        n_groups: k.
    """

    statistic: float
    df: int
    df_denominator: int | None
    p: float
    method: HomogeneityMethod
    n_groups: int


def proportion_homogeneity_test(
    proportions: ArrayLike, groups: ArrayLike, trials: ArrayLike | float
) -> HomogeneityResult:
    """Chi-square test that the pooled proportion is the same in every group.

    Args:
        proportions: (n,) per-unit proportions in [0, 1].
        groups: (n,) group labels; at least 2 groups.
        trials: (n,) trials per unit, or one common positive number.

    Returns:
        `HomogeneityResult` with method "chi2".
    """
    p = as_float_vector(proportions, "proportions")
    if np.any((p < 0) | (p > 1)):
        raise ValueError("proportions must lie in [0, 1]")
    codes, labels = as_group_labels(groups, "groups", n=p.shape[0])
    k = len(labels)
    if k < 2:
        raise ValueError(f"groups must have at least 2 distinct labels, got {k}")
    m = as_trials(trials, p.shape[0])
    successes = np.bincount(codes, weights=p * m, minlength=k)
    totals = np.bincount(codes, weights=m, minlength=k)
    table = np.column_stack([successes, totals - successes])
    column_totals = table.sum(axis=0)
    if np.any(column_totals <= 0):
        return HomogeneityResult(0.0, k - 1, None, 1.0, "chi2", k)
    expected = np.outer(totals, column_totals) / totals.sum()
    statistic = float(np.sum((table - expected) ** 2 / expected))
    return HomogeneityResult(
        statistic, k - 1, None, float(stats.chi2.sf(statistic, k - 1)), "chi2", k
    )


def homogeneity_test(
    values: ArrayLike, groups: ArrayLike, *, trials: ArrayLike | float | None = None
) -> HomogeneityResult:
    """Test that a measure does not vary across groups.

    Args:
        values: (n,) proportions (with `trials`) or reals (without).
        groups: (n,) group labels.
        trials: (n,) or common trials for proportions; None for reals, which
            then need replicates (more values than groups).

    Returns:
        `HomogeneityResult`: chi-square of proportions, or one-way ANOVA.
    """
    if trials is not None:
        return proportion_homogeneity_test(values, groups, trials)
    anova = one_way_anova(values, groups)
    return HomogeneityResult(
        anova.statistic, anova.df_between, anova.df_within, anova.p, "anova", anova.n_groups
    )
