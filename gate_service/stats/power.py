"""Minimum detectable effects at a given power (normal approximations).

- Correlation (Fisher z): the smallest |rho| a two-sided level-alpha test
  on n independent units detects with the given power,
  tanh((z_(1 - alpha/2) + z_power) / sqrt(n - 3)).
- Mean paired difference: (z_(1 - alpha/2) + z_power) * sd / sqrt(n)
  (method "normal"); method "t" uses Student quantiles with n - 1 df,
  (t_(1 - alpha/2) + t_power) * sd / sqrt(n), a slightly larger and, for
  small n, more honest value.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import stats

from .validation import check_choice, check_int, check_probability, check_real

PowerMethod = Literal["fisher_z", "normal", "t"]


@dataclass(frozen=True)
class PowerResult:
    """A minimum detectable effect.

    Attributes:
        effect: the minimum detectable effect (|rho|, or a mean difference).
        n: number of independent units.
        alpha: two-sided test level.
        power: the power at which `effect` is detected.
        method: "fisher_z" (correlation), "normal" or "t" (mean difference).
    """

    effect: float
    n: int
    alpha: float
    power: float
    method: PowerMethod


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
