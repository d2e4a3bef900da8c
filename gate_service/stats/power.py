"""Minimum detectable effects at a given power (normal approximations).

- Correlation (Fisher z): the smallest |rho| a two-sided level-alpha test
  on n independent units detects with the given power,
  tanh((z_(1 - alpha/2) + z_power) / sqrt(n - 3)).
- Mean paired difference: (z_(1 - alpha/2) + z_power) * sd / sqrt(n)
  (method "normal"); method "t" uses Student quantiles with n - 1 df,
  (t_(1 - alpha/2) + t_power) * sd / sqrt(n), a slightly larger and, for
  small n, more honest value.
- From a standard error (any design): (q_(1 - alpha/2) + q_power) * se,
  q the normal quantile, or Student's with `df` degrees of freedom. With
  the bootstrap standard error of a claim's own statistic under its own
  resampling scheme this carries the design effect of clusters or crossed
  keys and the statistic's own sampling law (e.g. Spearman's), which the
  iid Fisher-z formula does not.
- Variance ratio (overdispersion): under a scaled chi-square model, where
  the statistic is phi * chi2(df) when the variance is phi times binomial
  noise, the smallest phi detected is chi2_(1 - alpha)(df) / chi2_(1 - power)(df).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import stats

from .validation import check_choice, check_int, check_probability, check_real

PowerMethod = Literal["fisher_z", "normal", "t", "chi2_scaled"]


@dataclass(frozen=True)
class PowerResult:
    """A minimum detectable effect.

    Attributes:
        effect: the minimum detectable effect (|rho|, or a mean difference).
        n: number of independent units.
        alpha: two-sided test level.
        power: the power at which `effect` is detected.
        method: "fisher_z" (correlation), "normal" or "t" (mean difference, or
            any effect from its standard error), "chi2_scaled" (variance ratio).
        standard_error: the standard error the effect was scaled from, if any.
        df: the degrees of freedom of the t or chi-square quantiles, if any.
    """

    effect: float
    n: int
    alpha: float
    power: float
    method: PowerMethod
    standard_error: float | None = None
    df: int | None = None


def minimum_detectable_correlation(
    n: int, *, alpha: float = 0.05, power: float = 0.8
) -> PowerResult:
    """tanh((z_(1 - alpha/2) + z_power) / sqrt(n - 3)) for n >= 4 units."""
    n = check_int(n, "n", minimum=4)
    alpha = check_probability(alpha, "alpha")
    power = check_probability(power, "power")
    z = stats.norm.ppf(1.0 - alpha / 2.0) + stats.norm.ppf(power)
    return PowerResult(float(np.tanh(z / np.sqrt(n - 3))), n, alpha, power, "fisher_z")


def minimum_detectable_mean_difference(
    n: int, sd: float, *, alpha: float = 0.05, power: float = 0.8, method: str = "normal"
) -> PowerResult:
    """Minimum detectable mean paired difference for n >= 2 units with difference sd `sd`."""
    n = check_int(n, "n", minimum=2)
    sd = check_real(sd, "sd")
    if sd < 0:
        raise ValueError(f"sd must be non-negative, got {sd}")
    alpha = check_probability(alpha, "alpha")
    power = check_probability(power, "power")
    checked = check_choice(method, "method", ("normal", "t"))
    if checked == "normal":
        z = stats.norm.ppf(1.0 - alpha / 2.0) + stats.norm.ppf(power)
    else:
        z = stats.t.ppf(1.0 - alpha / 2.0, n - 1) + stats.t.ppf(power, n - 1)
    return PowerResult(float(z * sd / np.sqrt(n)), n, alpha, power, checked)  # type: ignore[arg-type]


def minimum_detectable_effect(
    standard_error: float,
    n: int,
    *,
    alpha: float = 0.05,
    power: float = 0.8,
    df: int | None = None,
) -> PowerResult:
    """(q_(1 - alpha/2) + q_power) * standard_error: normal quantiles, or Student's with `df`.

    Args:
        standard_error: the standard error of the statistic the test decides on
            (a positive finite number).
        n: the independent units it was computed on (recorded only).
        df: degrees of freedom of Student quantiles (at least 1); None for normal.
    """
    se = check_real(standard_error, "standard_error")
    if not se > 0:
        raise ValueError(f"standard_error must be positive, got {se}")
    n = check_int(n, "n", minimum=1)
    alpha = check_probability(alpha, "alpha")
    power = check_probability(power, "power")
    if df is None:
        q = stats.norm.ppf(1.0 - alpha / 2.0) + stats.norm.ppf(power)
        return PowerResult(float(q * se), n, alpha, power, "normal", se, None)
    df = check_int(df, "df", minimum=1)
    q = stats.t.ppf(1.0 - alpha / 2.0, df) + stats.t.ppf(power, df)
    return PowerResult(float(q * se), n, alpha, power, "t", se, df)


def minimum_detectable_variance_ratio(
    df: int, n: int, *, alpha: float = 0.05, power: float = 0.8
) -> PowerResult:
    """chi2_(1 - alpha)(df) / chi2_(1 - power)(df): the smallest variance ratio phi detected.

    Args:
        df: degrees of freedom of the overdispersion chi-square (at least 1).
        n: the units it was computed on (recorded only).
    """
    df = check_int(df, "df", minimum=1)
    n = check_int(n, "n", minimum=1)
    alpha = check_probability(alpha, "alpha")
    power = check_probability(power, "power")
    ratio = stats.chi2.ppf(1.0 - alpha, df) / stats.chi2.ppf(1.0 - power, df)
    return PowerResult(float(ratio), n, alpha, power, "chi2_scaled", None, df)
