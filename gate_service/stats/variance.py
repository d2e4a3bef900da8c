"""Analysis of variance: one-way F, and a two-way (target x source) decomposition.

One-way ANOVA: F = (SS_between / (k - 1)) / (SS_within / (n - k)), as
`scipy.stats.f_oneway`. With SS_within = 0, F is +inf (p = 0) when
SS_between > 0 and NaN otherwise.

Two-way decomposition of a crossed design, values y at (target, source)
cells, possibly several replicates per cell, possibly missing cells:

- Sums of squares are sequential (type I): target first, then source
  given target, then the target x source interaction given both, then the
  residual (within-cell). When the design is complete and balanced (every
  cell present with the same number of values) this equals the classical
  balanced formulas, which are then used directly, and the order does not
  matter. When cells are missing or counts differ, the source SS comes from
  a least-squares fit of the additive model and the shares depend on the
  order (target first); `balanced` is False then.
- With one value per cell the interaction cannot be told apart from noise:
  `ss_interaction`, `df_interaction` and `share_interaction` are None and
  the remainder after target and source is `residual` (interaction plus
  noise). With replicates in at least one cell the interaction and
  residual are separate.
- Shares are SS / SS_total and sum to 1; NaN when SS_total = 0.

Numerics: every sum of squares is formed from centred values. y is first
shifted by its mean (for data such as 1e12 + small values the shift is
exact, so nothing of the small part is lost); group means of the shifted
values get a second, correcting pass; between-group SS are computed
directly as sum_g n_g (mean_g - mean)^2 and within-group SS from the
deviations, never as a difference of raw sums of squares. One-way ANOVA
matches the certified F of the NIST StRD datasets SmLs01-09, AtmWtAg and
SiRstv (tests/stats/test_nist_anova.py). The summing of raw values per
group before this gave F = 1785.6 on SmLs09 (certified 2001).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from .validation import FloatArray, IntArray, as_float_vector, as_group_labels


@dataclass(frozen=True)
class AnovaResult:
    """One-way ANOVA.

    Attributes:
        statistic: F.
        df_between: k - 1.
        df_within: n - k.
        p: f.sf(F, df_between, df_within).
        ss_between, ss_within: sums of squares.
        n_groups: k.
    """

    statistic: float
    df_between: int
    df_within: int
    p: float
    ss_between: float
    ss_within: float
    n_groups: int


@dataclass(frozen=True)
class VarianceDecomposition:
    """Two-way decomposition of a target x source design (see the module docstring).

    Attributes:
        ss_target, ss_source, ss_residual, ss_total: sums of squares.
        ss_interaction: None without replicates.
        df_target, df_source, df_residual: degrees of freedom.
        df_interaction: None without replicates.
        share_target, share_source, share_residual: SS / SS_total.
        share_interaction: None without replicates.
        n_targets, n_sources: levels of each factor.
        n_cells: (target, source) cells with at least one value.
        complete: every cell has a value.
        balanced: complete with the same count in every cell.
        replicated: some cell has more than one value (interaction separable).
    """

    ss_target: float
    ss_source: float
    ss_interaction: float | None
    ss_residual: float
    ss_total: float
    df_target: int
    df_source: int
    df_interaction: int | None
    df_residual: int
    share_target: float
    share_source: float
    share_interaction: float | None
    share_residual: float
    n_targets: int
    n_sources: int
    n_cells: int
    complete: bool
    balanced: bool
    replicated: bool


def _centred(values: FloatArray) -> FloatArray:
    """values (n,) minus their mean, corrected by a second pass (mean 0 up to rounding)."""
    shifted = values - values.mean()
    return shifted - shifted.mean()


@dataclass(frozen=True, eq=False)
class _Groups:
    """Group means of centred values, and the deviations from them.

    Attributes:
        counts: (k,) group sizes.
        means: (k,) group means (two-pass: the mean of the deviations from a
            first estimate is added back).
        deviations: (n,) value minus its group's mean.
    """

    counts: IntArray
    means: FloatArray
    deviations: FloatArray

    @property
    def within(self) -> float:
        """Sum over groups of squared deviations from the group mean."""
        return float(self.deviations @ self.deviations)

    def between(self, grand_mean: float) -> float:
        """sum_g n_g (mean_g - grand_mean)^2 over the non-empty groups."""
        offsets = self.means - grand_mean
        return float(np.sum(self.counts * offsets * offsets))


def _groups(centred: FloatArray, codes: IntArray, n_levels: int) -> _Groups:
    counts = np.bincount(codes, minlength=n_levels)
    size = np.maximum(counts, 1)
    means = np.bincount(codes, weights=centred, minlength=n_levels) / size
    means += np.bincount(codes, weights=centred - means[codes], minlength=n_levels) / size
    return _Groups(counts, means, centred - means[codes])


def one_way_anova(values: ArrayLike, groups: ArrayLike) -> AnovaResult:
    """One-way ANOVA F-test that the group means are equal.

    Args:
        values: (n,) finite reals.
        groups: (n,) group labels; at least 2 groups and n > number of groups.

    Returns:
        `AnovaResult` (equal to `scipy.stats.f_oneway` on the groups).
    """
    y = as_float_vector(values, "values")
    codes, labels = as_group_labels(groups, "groups", n=y.shape[0])
    k, n = len(labels), y.shape[0]
    if k < 2:
        raise ValueError(f"groups must have at least 2 distinct labels, got {k}")
    if n <= k:
        raise ValueError(f"values must have more entries than groups (n = {n}, groups = {k})")
    return _anova(y, codes, k)


def _anova(y: FloatArray, codes: IntArray, k: int) -> AnovaResult:
    n = y.shape[0]
    centred = _centred(y)
    groups = _groups(centred, codes, k)
    ss_within = groups.within
    ss_between = groups.between(float(centred.mean()))
    df_between, df_within = k - 1, n - k
    if ss_within > 0:
        f = (ss_between / df_between) / (ss_within / df_within)
    else:
        f = float("inf") if ss_between > 0 else float("nan")
    p = float(stats.f.sf(f, df_between, df_within)) if not np.isnan(f) else float("nan")
    return AnovaResult(f, df_between, df_within, p, ss_between, ss_within, k)


def _additive_rss(
    y: FloatArray, target: IntArray, source: IntArray, n_targets: int, n_sources: int
) -> tuple[float, int]:
    """Residual SS and rank of the least-squares fit y ~ 1 + target + source.

    y should be centred (or residualised on target, which leaves the
    residuals unchanged), so that the fit does not carry a large offset.
    """
    n = y.shape[0]
    design = np.zeros((n, n_targets + n_sources - 1))
    design[:, 0] = 1.0
    rows = np.arange(n)
    design[rows, target] = 1.0  # target level 0 falls on the intercept column
    keep = source > 0
    design[rows[keep], n_targets + source[keep] - 1] = 1.0
    coefficients, _, rank, _ = np.linalg.lstsq(design, y, rcond=None)
    residuals = y - design @ coefficients
    return float(residuals @ residuals), int(rank)


def two_way_variance_decomposition(
    values: ArrayLike, target: ArrayLike, source: ArrayLike
) -> VarianceDecomposition:
    """Decompose the variance of y over a crossed target x source design.

    Args:
        values: (n,) finite reals, one per (unit, replicate).
        target: (n,) target labels.
        source: (n,) source labels.

    Returns:
        `VarianceDecomposition` (sums of squares equal to statsmodels'
        `anova_lm(ols("y ~ C(target) + C(source)"), typ=1)`, or with
        `C(target) * C(source)` when replicated).
    """
    y = as_float_vector(values, "values", min_size=2)
    n = y.shape[0]
    t_codes, t_labels = as_group_labels(target, "target", n=n)
    s_codes, s_labels = as_group_labels(source, "source", n=n)
    n_t, n_s = len(t_labels), len(s_labels)
    if n_t < 2:
        raise ValueError(f"target must have at least 2 levels, got {n_t}")
    if n_s < 2:
        raise ValueError(f"source must have at least 2 levels, got {n_s}")

    cell_codes = t_codes * n_s + s_codes
    cell_counts = np.bincount(cell_codes, minlength=n_t * n_s)
    n_cells = int(np.count_nonzero(cell_counts))
    complete = n_cells == n_t * n_s
    balanced = complete and bool(np.all(cell_counts == cell_counts[0]))
    replicated = n_cells < n

    centred = _centred(y)
    grand_mean = float(centred.mean())
    ss_total = float(centred @ centred)
    targets = _groups(centred, t_codes, n_t)
    ss_target = targets.between(grand_mean)
    if balanced:
        # orthogonal design: the additive fit is grand + target + source effects
        sources = _groups(centred, s_codes, n_s)
        ss_source = sources.between(grand_mean)
        rank_additive = n_t + n_s - 1
        residuals = targets.deviations - (sources.means[s_codes] - grand_mean)
        rss_additive = float(residuals @ residuals)
    else:
        rss_additive, rank_additive = _additive_rss(targets.deviations, t_codes, s_codes, n_t, n_s)
        ss_source = max(0.0, targets.within - rss_additive)
    df_target, df_source = n_t - 1, rank_additive - n_t

    ss_interaction: float | None = None
    df_interaction: int | None = None
    if replicated:
        ss_residual = _groups(centred, cell_codes, n_t * n_s).within
        df_residual = n - n_cells
        ss_interaction = max(0.0, rss_additive - ss_residual)
        df_interaction = n_cells - rank_additive
    else:
        ss_residual = rss_additive
        df_residual = n - rank_additive

    def share(ss: float) -> float:
        return ss / ss_total if ss_total > 0 else float("nan")

    return VarianceDecomposition(
        ss_target=ss_target,
        ss_source=ss_source,
        ss_interaction=ss_interaction,
        ss_residual=ss_residual,
        ss_total=ss_total,
        df_target=df_target,
        df_source=df_source,
        df_interaction=df_interaction,
        df_residual=df_residual,
        share_target=share(ss_target),
        share_source=share(ss_source),
        share_interaction=None if ss_interaction is None else share(ss_interaction),
        share_residual=share(ss_residual),
        n_targets=n_t,
        n_sources=n_s,
        n_cells=n_cells,
        complete=complete,
        balanced=balanced,
        replicated=replicated,
    )
