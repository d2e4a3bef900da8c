"""Confidence intervals: percentile and BCa from a bootstrap distribution, and t.

Quantiles are numpy's default ("linear", Hyndman-Fan type 7), the same as
`scipy.stats.bootstrap`, so a shared bootstrap distribution gives the same
interval as scipy.

BCa (Efron & Tibshirani 1993, 14.3):
    z0 = Phi^-1((#{theta* < theta_hat} + #{theta* <= theta_hat}) / (2 B))
    (ties with the estimate count one half, as in scipy),
    a = sum(d^3) / (6 (sum d^2)^(3/2)), d = mean(theta_(j)) - theta_(j)
    over the jackknife values theta_(j),
    alpha_lo = Phi(z0 + (z0 + z_(alpha/2)) / (1 - a (z0 + z_(alpha/2)))),
    alpha_hi the same with z_(1 - alpha/2),
    interval = the alpha_lo and alpha_hi quantiles of the distribution.
Choices where the formula breaks down: when the jackknife values do not
vary (sum d^2 = 0) the acceleration is taken as 0 (the bias-corrected
percentile interval); when the estimate lies outside the distribution
(z0 infinite) BCa is undefined and the interval is (NaN, NaN), as in scipy.

t interval (Student): estimate +- t_(df, (1 + level)/2) * standard_error.
`t_interval` takes the estimate, its standard error and df (e.g. a cluster
bootstrap's standard error with G - 1 df); `mean_t_interval` is the
one-sample interval of a mean, mean +- t_(n-1) * sd / sqrt(n) with sd at
ddof = 1, equal to ``scipy.stats.t.interval(level, n - 1, mean, sem)``.
Bootstrap percentile intervals of a mean under-cover at small n (they use a
normal-like quantile and a standard error biased by sqrt((n - 1)/n)); the t
interval does not, for data near normal.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.special import ndtr, ndtri, stdtrit

from .validation import FloatArray, as_float_vector, check_probability, check_real

IntervalMethod = Literal["percentile", "bca"]
INTERVAL_METHODS: tuple[str, ...] = ("percentile", "bca")


@dataclass(frozen=True)
class Interval:
    """A two-sided confidence interval.

    Attributes:
        low, high: the bounds (NaN when undefined, e.g. no finite draws).
        level: the confidence level, e.g. 0.95.
        method: "percentile" | "bca".
        n_used: number of finite bootstrap values the interval used.
        bias_correction: BCa's z0 (None for percentile).
        acceleration: BCa's a (None for percentile).
    """

    low: float
    high: float
    level: float
    method: IntervalMethod
    n_used: int
    bias_correction: float | None = None
    acceleration: float | None = None


@dataclass(frozen=True)
class TInterval:
    """A two-sided Student t interval, estimate +- t_(df, (1 + level)/2) * standard_error.

    Attributes:
        low, high: the bounds.
        level: the confidence level, e.g. 0.95.
        estimate: the centre.
        standard_error: the scale.
        df: degrees of freedom.
        n_used: the values behind the estimate (`mean_t_interval`); 0 when only a
            standard error was given (`t_interval`).
        method: always "t".
    """

    low: float
    high: float
    level: float
    estimate: float
    standard_error: float
    df: float
    n_used: int
    method: Literal["t"] = "t"


def _finite(values: ArrayLike, name: str) -> FloatArray:
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be an array of real numbers") from error
    if array.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {array.shape}")
    return array[np.isfinite(array)]


def percentile_interval(distribution: ArrayLike, *, level: float = 0.95) -> Interval:
    """Percentile interval: the (1 - level)/2 and (1 + level)/2 quantiles.

    Args:
        distribution: (B,) bootstrap values; NaN entries (degenerate draws)
            are ignored.
        level: confidence level in (0, 1).
    """
    finite = _finite(distribution, "distribution")
    level = check_probability(level, "level")
    return percentile_of_finite(finite, level)


def percentile_of_finite(finite: FloatArray, level: float) -> Interval:
    """`percentile_interval` of (B',) draws already checked: finite, and a valid level."""
    if finite.shape[0] == 0:
        return Interval(np.nan, np.nan, level, "percentile", 0)
    alpha = (1.0 - level) / 2.0
    low, high = np.quantile(finite, [alpha, 1.0 - alpha])
    return Interval(float(low), float(high), level, "percentile", int(finite.shape[0]))


def acceleration(jackknife_values: ArrayLike) -> float:
    """BCa acceleration from leave-one-out values (J,); NaN entries ignored; 0 if constant."""
    finite = _finite(jackknife_values, "jackknife_values")
    return _acceleration(finite)


def _acceleration(finite: FloatArray) -> float:
    if finite.shape[0] < 2:
        return 0.0
    deviations = finite.mean() - finite
    squares = float(np.sum(deviations**2))
    if squares <= 0.0:
        return 0.0
    return float(np.sum(deviations**3) / (6.0 * squares**1.5))


def bca_interval(
    distribution: ArrayLike,
    estimate: float,
    jackknife_values: ArrayLike,
    *,
    level: float = 0.95,
) -> Interval:
    """Bias-corrected and accelerated interval (formulas in the module docstring).

    Args:
        distribution: (B,) bootstrap values; NaN entries ignored.
        estimate: the statistic at the original data (unit weights).
        jackknife_values: (J,) leave-one-out values (units, clusters or
            levels, per the scheme); NaN entries ignored.
        level: confidence level in (0, 1).
    """
    finite = _finite(distribution, "distribution")
    jackknife = _finite(jackknife_values, "jackknife_values")
    level = check_probability(level, "level")
    try:
        theta = float(estimate)
    except (TypeError, ValueError) as error:
        raise ValueError("estimate must be a real number") from error
    return bca_of_finite(finite, theta, jackknife, level)


def bca_of_finite(
    finite: FloatArray, estimate: float, jackknife: FloatArray, level: float
) -> Interval:
    """`bca_interval` of (B',) draws and (J',) jackknife values already checked (finite),
    a real estimate and a valid level."""
    n_used = int(finite.shape[0])
    accel = _acceleration(jackknife)
    if n_used == 0 or not np.isfinite(estimate):
        return Interval(np.nan, np.nan, level, "bca", n_used, np.nan, accel)
    below = np.count_nonzero(finite < estimate) + np.count_nonzero(finite <= estimate)
    proportion = below / (2.0 * n_used)
    z0 = float(ndtri(proportion))
    if not np.isfinite(z0):
        return Interval(np.nan, np.nan, level, "bca", n_used, z0, accel)
    z_low = float(ndtri((1.0 - level) / 2.0))
    bounds = []
    for z in (z_low, -z_low):
        shifted = z0 + z
        bounds.append(float(ndtr(z0 + shifted / (1.0 - accel * shifted))))
    low, high = np.quantile(finite, bounds)
    return Interval(float(low), float(high), level, "bca", n_used, z0, accel)


def t_interval(
    estimate: float, standard_error: float, df: float, *, level: float = 0.95
) -> TInterval:
    """Student t interval: estimate +- t_(df, (1 + level)/2) * standard_error.

    Args:
        estimate: the point estimate (finite).
        standard_error: its standard error (finite, >= 0).
        df: degrees of freedom (finite, > 0), e.g. n - 1 or G - 1 clusters.
        level: confidence level in (0, 1).

    Returns:
        `TInterval` with n_used 0.
    """
    theta = check_real(estimate, "estimate")
    se = check_real(standard_error, "standard_error")
    if se < 0.0:
        raise ValueError(f"standard_error must be at least 0, got {standard_error}")
    freedom = check_real(df, "df")
    if freedom <= 0.0:
        raise ValueError(f"df must be positive, got {df}")
    level = check_probability(level, "level")
    return _t(theta, se, freedom, level, 0)


def _t(estimate: float, standard_error: float, df: float, level: float, n_used: int) -> TInterval:
    half = float(stdtrit(df, (1.0 + level) / 2.0)) * standard_error
    return TInterval(estimate - half, estimate + half, level, estimate, standard_error, df, n_used)


def mean_t_interval(values: ArrayLike, *, level: float = 0.95) -> TInterval:
    """One-sample t interval of the mean of `values` (n,), n >= 2: mean +- t_(n-1) sd/sqrt(n).

    Returns:
        `TInterval` with df = n - 1, standard_error = sd / sqrt(n) (ddof = 1)
        and n_used = n; equal to ``scipy.stats.t.interval``.
    """
    array = as_float_vector(values, "values", min_size=2)
    level = check_probability(level, "level")
    n = int(array.shape[0])
    standard_error = float(array.std(ddof=1)) / float(np.sqrt(n))
    return _t(float(array.mean()), standard_error, float(n - 1), level, n)
