"""Overdispersion of proportions against binomial evaluation noise.

Do units in a group (e.g. sources evaluated on one target) differ by more
than binomial noise of m_i trials would make them? For unit i of group g
with observed proportion p_i out of m_i trials:

    p_bar_g  = sum_i m_i p_i / sum_i m_i          (pooled; the plain mean when m is common)
    chi2_g   = sum_i (p_i - p_bar_g)^2 / (p_bar_g (1 - p_bar_g) / m_i)
    df_g     = k_g - 1                            (k_g units in the group)
    chi2     = sum_g chi2_g,  df = sum_g df_g,  ratio = chi2 / df,
    p        = chi2.sf(chi2, df).

Under pure binomial noise ratio ~ 1; ratio >> 1 means real differences.
With the pooled mean chi2_g is the Pearson chi-square of the group's
k_g x 2 table (successes, failures), so the binomial variance is the one
the data estimate.

Choice: a group with p_bar_g in {0, 1} (every trial failed, or every trial
succeeded) has no binomial variance to compare against and carries no
information; it contributes 0 to chi2 and is excluded from df (its entry
is marked `excluded`). A group with one unit contributes 0 and df 0.
With df = 0 overall, ratio and p are NaN.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from .validation import as_float_vector, as_group_labels, as_trials


@dataclass(frozen=True)
class GroupDispersion:
    """One group's contribution.

    Attributes:
        group: the group label.
        k: number of units in the group.
        mean: pooled proportion p_bar_g.
        chi2: the group's chi-square (0 when excluded).
        df: k - 1, or 0 when excluded.
        ratio: chi2 / df (NaN when df = 0).
        excluded: True when p_bar_g is 0 or 1.
    """

    group: Any
    k: int
    mean: float
    chi2: float
    df: int
    ratio: float
    excluded: bool


@dataclass(frozen=True)
class OverdispersionResult:
    """Overdispersion chi-square over all groups.

    Attributes:
        chi2: sum of the groups' chi-squares.
        df: sum of the included groups' df.
        ratio: chi2 / df, the variance ratio against binomial noise (NaN if df = 0).
        p: chi2.sf(chi2, df) (NaN if df = 0).
        n_groups: number of groups.
        n_excluded: groups with pooled proportion 0 or 1.
        per_group: one `GroupDispersion` per group, in sorted label order.
    """

    chi2: float
    df: int
    ratio: float
    p: float
    n_groups: int
    n_excluded: int
    per_group: tuple[GroupDispersion, ...]


def overdispersion_test(
    proportions: ArrayLike, groups: ArrayLike, trials: ArrayLike | float
) -> OverdispersionResult:
    """Chi-square test of overdispersion of proportions (formulas in the module docstring).

    Args:
        proportions: (n,) per-unit proportions p_i in [0, 1].
        groups: (n,) group labels (integers or strings).
        trials: m_i per unit, (n,), or one common positive number.

    Returns:
        `OverdispersionResult`.
    """
    p = as_float_vector(proportions, "proportions")
    if np.any((p < 0) | (p > 1)):
        raise ValueError("proportions must lie in [0, 1]")
    codes, labels = as_group_labels(groups, "groups", n=p.shape[0])
    m = as_trials(trials, p.shape[0])
    entries = []
    for code, label in enumerate(labels):
        members = codes == code
        p_g, m_g = p[members], m[members]
        mean = float(np.sum(m_g * p_g) / np.sum(m_g))
        k = int(p_g.shape[0])
        excluded = mean <= 0.0 or mean >= 1.0
        if excluded:
            chi2, df = 0.0, 0
        else:
            chi2 = float(np.sum(m_g * (p_g - mean) ** 2) / (mean * (1.0 - mean)))
            df = k - 1
        ratio = chi2 / df if df > 0 else float("nan")
        entries.append(GroupDispersion(label, k, mean, chi2, df, ratio, excluded))
    chi2_total = float(sum(entry.chi2 for entry in entries))
    df_total = int(sum(entry.df for entry in entries))
    if df_total > 0:
        ratio_total = chi2_total / df_total
        p_value = float(stats.chi2.sf(chi2_total, df_total))
    else:
        ratio_total = p_value = float("nan")
    return OverdispersionResult(
        chi2=chi2_total,
        df=df_total,
        ratio=ratio_total,
        p=p_value,
        n_groups=len(entries),
        n_excluded=sum(entry.excluded for entry in entries),
        per_group=tuple(entries),
    )
