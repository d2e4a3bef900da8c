"""How many independent units (or levels per key) give a stated power at a stated effect.

Formulas, each for a two-sided level-alpha test:

- iid Pearson correlation (Fisher z): n = ceil(((z_(1-a/2) + z_power) / atanh(r))^2 + 3).
- iid Spearman correlation: the same with Bonett and Wright's (2000) variance of Fisher's
  z of a Spearman coefficient, (1 + r^2 / 2) / (n - 3):
  n = ceil((1 + r^2 / 2) ((z_(1-a/2) + z_power) / atanh(r))^2 + 3).
- iid mean paired difference (Student t): the smallest n >= 2 with
  (t_(1-a/2, n-1) + t_(power, n-1)) sd / sqrt(n) <= effect.
- any scheme, from a pilot's standard error: the variance of the deciding statistic falls
  as 1 / (levels of each resampled key), so a design with `levels` per key and standard
  error `se` reaches the effect at ceil(levels * ((q_(1-a/2) + q_power) se / effect)^2)
  levels per key (q normal, or Student's with the pilot's df). For a one-way cluster
  scheme that is exact under equal cluster sizes; for crossed and shared designs it holds
  where the per-key variance terms dominate the interaction term (which falls faster,
  as 1 / levels^2), so it errs on the side of too many levels.
- a correlation under a cluster, crossed or shared scheme, by simulation from the pilot
  (`design_simulation`): the method "simulation".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import stats

from .validation import check_int, check_probability, check_real

NeededMethod = Literal["fisher_z", "bonett_wright", "paired_t", "se_scaling", "simulation"]
#: The most units (or levels) a search will try; beyond it the answer is "more than".
MAX_UNITS = 10_000_000


@dataclass(frozen=True)
class UnitsNeeded:
    """Units (or levels per key) for `power` at `effect`.

    Attributes:
        units: independent units needed (for se_scaling: levels of each resampled key).
        effect: the effect it is computed at (a correlation or a mean difference).
        alpha: two-sided test level.
        power: the power reached at `units`.
        method: which formula (module docstring).
        capped: True when `units` is `MAX_UNITS` and more would be needed.
    """

    units: int
    effect: float
    alpha: float
    power: float
    method: NeededMethod
    capped: bool = False


def _effect(effect: float, *, correlation: bool) -> float:
    value = abs(check_real(effect, "effect"))
    if not value > 0:
        raise ValueError("effect must be non-zero: no design detects an effect of 0")
    if correlation and not value < 1:
        raise ValueError(f"effect: a correlation's magnitude must lie below 1, got {effect}")
    return value


def _z(alpha: float, power: float) -> float:
    return float(stats.norm.ppf(1.0 - alpha / 2.0) + stats.norm.ppf(power))


def _result(
    raw: float, effect: float, alpha: float, power: float, method: NeededMethod, minimum: int
) -> UnitsNeeded:
    units = max(minimum, math.ceil(raw - 1e-9))
    if units > MAX_UNITS:
        return UnitsNeeded(MAX_UNITS, effect, alpha, power, method, capped=True)
    return UnitsNeeded(units, effect, alpha, power, method)


def units_for_correlation(
    effect: float, *, metric: str = "pearson", alpha: float = 0.05, power: float = 0.8
) -> UnitsNeeded:
    """Independent units for an iid Pearson (Fisher z) or Spearman (Bonett-Wright) test."""
    r = _effect(effect, correlation=True)
    alpha = check_probability(alpha, "alpha")
    power = check_probability(power, "power")
    if metric not in ("pearson", "spearman"):
        raise ValueError(f"metric must be pearson or spearman, got {metric!r}")
    base = (_z(alpha, power) / math.atanh(r)) ** 2
    if metric == "spearman":
        return _result((1 + r * r / 2) * base + 3, r, alpha, power, "bonett_wright", 4)
    return _result(base + 3, r, alpha, power, "fisher_z", 4)


def units_for_mean_difference(
    effect: float, sd: float, *, alpha: float = 0.05, power: float = 0.8
) -> UnitsNeeded:
    """Independent units for a paired t test of a mean difference with difference sd `sd`."""
    delta = _effect(effect, correlation=False)
    sd = check_real(sd, "sd")
    if not sd > 0:
        raise ValueError(f"sd must be positive, got {sd}")
    alpha = check_probability(alpha, "alpha")
    power = check_probability(power, "power")

    def reaches(n: int) -> bool:
        q = stats.t.ppf(1.0 - alpha / 2.0, n - 1) + stats.t.ppf(power, n - 1)
        return bool(q * sd / np.sqrt(n) <= delta)

    high = max(2, math.ceil((_z(alpha, power) * sd / delta) ** 2))
    while not reaches(high):
        if high >= MAX_UNITS:
            return UnitsNeeded(MAX_UNITS, delta, alpha, power, "paired_t", capped=True)
        high = min(MAX_UNITS, high * 2)
    low = 1  # reaches(1) is undefined (no df): the answer is at least 2
    while high - low > 1:
        middle = (low + high) // 2
        if middle >= 2 and reaches(middle):
            high = middle
        else:
            low = middle
    return UnitsNeeded(high, delta, alpha, power, "paired_t")


def levels_from_standard_error(
    effect: float,
    standard_error: float,
    levels: int,
    *,
    alpha: float = 0.05,
    power: float = 0.8,
    df: int | None = None,
) -> UnitsNeeded:
    """Levels per resampled key for `power` at `effect`, scaled from a pilot.

    Args:
        standard_error: the pilot's standard error of the deciding statistic under the
            claim's own scheme (positive).
        levels: the pilot's levels of each resampled key (its units, for iid).
        df: Student degrees of freedom of the pilot's interval; None for normal quantiles.
    """
    delta = _effect(effect, correlation=False)
    se = check_real(standard_error, "standard_error")
    if not se > 0:
        raise ValueError(f"standard_error must be positive, got {se}")
    levels = check_int(levels, "levels", minimum=2)
    alpha = check_probability(alpha, "alpha")
    power = check_probability(power, "power")
    if df is None:
        q = _z(alpha, power)
    else:
        df = check_int(df, "df", minimum=1)
        q = float(stats.t.ppf(1.0 - alpha / 2.0, df) + stats.t.ppf(power, df))
    return _result(levels * (q * se / delta) ** 2, delta, alpha, power, "se_scaling", 2)
