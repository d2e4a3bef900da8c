"""Tests on paired differences: the exact sign-flip test and the paired t-test.

Sign-flip test. Under the null each paired difference d_i is symmetric
about 0, so flipping signs leaves the distribution of T = sum(s_i d_i)
unchanged. The p-value is the fraction of sign patterns whose T is at
least as extreme as the observed one:

- two-sided: #{|T*| >= |T|}; "greater": #{T* >= T}; "less": #{T* <= T}.
- Exact (n <= max_exact_n, default 20): all 2^n patterns, p = count / 2^n.
  Patterns are enumerated as the sums of every pattern of the first half
  plus every pattern of the second half, in blocks, so n = 20 is 2^20 sums.
- Monte Carlo (n > max_exact_n): n_resamples patterns drawn from `rng`,
  p = (1 + count) / (1 + n_resamples) (the observed pattern counts as one).
- "At least as extreme" allows a tolerance of 1e-12 * sum|d_i|, so that
  patterns equal to the observed one in exact arithmetic count despite
  rounding.
- Zero differences are kept: they count in n, and their sign flips change
  nothing, so every T* value occurs 2^n_zero times.
- min_attainable_p: exact two-sided 2 / 2^(n - n_zero) (= 2/2^n without
  zeros), one-sided 1 / 2^(n - n_zero), 1 when all differences are 0;
  Monte Carlo 1 / (1 + n_resamples).

The mean is the reported statistic; testing the sum is the same test.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from .validation import (
    FloatArray,
    as_float_vector,
    check_choice,
    check_generator,
    check_int,
    check_real,
)

Alternative = Literal["two-sided", "greater", "less"]
ALTERNATIVES: tuple[str, ...] = ("two-sided", "greater", "less")
MAX_EXACT_N = 24
_BLOCK = 1 << 20
_TOLERANCE = 1e-12


@dataclass(frozen=True)
class SignFlipResult:
    """Sign-flip test of paired differences (formulas in the module docstring).

    Attributes:
        statistic: the mean difference.
        p: the p-value.
        exact: True for full enumeration, False for Monte Carlo.
        n: number of differences (zeros included).
        n_zero: number of zero differences.
        n_patterns: sign patterns evaluated: 2^n (exact) or n_resamples.
        min_attainable_p: the smallest p this n (and method) can give.
        alternative: "two-sided" | "greater" | "less".
    """

    statistic: float
    p: float
    exact: bool
    n: int
    n_zero: int
    n_patterns: int
    min_attainable_p: float
    alternative: Alternative


@dataclass(frozen=True)
class PairedTResult:
    """Paired (one-sample) t-test of the differences against `null`.

    Attributes:
        statistic: t = (mean - null) / (sd / sqrt(n)); +-inf when sd = 0 and
            mean != null, NaN when sd = 0 and mean == null (as scipy).
        df: n - 1.
        p: p-value for `alternative`.
        mean: mean difference.
        standard_error: sd / sqrt(n), sd with ddof = 1.
        n: number of differences.
        null: the null mean.
        alternative: "two-sided" | "greater" | "less".
    """

    statistic: float
    df: int
    p: float
    mean: float
    standard_error: float
    n: int
    null: float
    alternative: Alternative


def _all_pattern_sums(values: FloatArray) -> FloatArray:
    """sum(s_i v_i) for all 2^m sign patterns of v, shape (2^m,)."""
    sums = np.zeros(1)
    for value in values:
        sums = np.concatenate([sums + value, sums - value])
    return sums


def _count_extreme(totals: FloatArray, observed: float, alternative: str, tolerance: float) -> int:
    if alternative == "greater":
        return int(np.count_nonzero(totals >= observed - tolerance))
    if alternative == "less":
        return int(np.count_nonzero(totals <= observed + tolerance))
    return int(np.count_nonzero(np.abs(totals) >= abs(observed) - tolerance))


def _exact_count(d: FloatArray, observed: float, alternative: str, tolerance: float) -> int:
    half = d.shape[0] // 2
    first, second = _all_pattern_sums(d[:half]), _all_pattern_sums(d[half:])
    rows = max(1, _BLOCK // second.shape[0])
    count = 0
    for start in range(0, first.shape[0], rows):
        block = first[start : start + rows, np.newaxis] + second[np.newaxis, :]
        count += _count_extreme(block.ravel(), observed, alternative, tolerance)
    return count


def _monte_carlo_count(
    d: FloatArray,
    observed: float,
    alternative: str,
    tolerance: float,
    rng: np.random.Generator,
    n_resamples: int,
) -> int:
    rows = max(1, _BLOCK // d.shape[0])
    total = float(d.sum())
    count = 0
    for start in range(0, n_resamples, rows):
        flips = rng.random((min(rows, n_resamples - start), d.shape[0])) < 0.5
        totals = total - 2.0 * (flips @ d)
        count += _count_extreme(totals, observed, alternative, tolerance)
    return count


def sign_flip_test(
    differences: ArrayLike,
    *,
    alternative: str = "two-sided",
    rng: np.random.Generator | None = None,
    n_resamples: int = 10_000,
    max_exact_n: int = 20,
) -> SignFlipResult:
    """Sign-flip (paired permutation) test that the differences are centred at 0.

    Args:
        differences: (n,) paired differences, one per independent unit.
        alternative: "two-sided" | "greater" (mean > 0) | "less".
        rng: required when n > max_exact_n (Monte Carlo); unused otherwise.
        n_resamples: Monte Carlo sign patterns.
        max_exact_n: enumerate all 2^n patterns up to this n (at most 24).

    Returns:
        `SignFlipResult`.
    """
    d = as_float_vector(differences, "differences")
    checked = check_choice(alternative, "alternative", ALTERNATIVES)
    max_exact_n = check_int(max_exact_n, "max_exact_n", minimum=1)
    if max_exact_n > MAX_EXACT_N:
        raise ValueError(f"max_exact_n must be at most {MAX_EXACT_N}, got {max_exact_n}")
    n = d.shape[0]
    exact = n <= max_exact_n
    if not exact:
        n_resamples = check_int(n_resamples, "n_resamples", minimum=1)
        if rng is None:
            raise ValueError(
                f"rng is required for the Monte Carlo sign-flip test (n = {n} > max_exact_n)"
            )
        check_generator(rng)
    n_zero = int(np.count_nonzero(d == 0.0))
    observed = float(d.sum())
    tolerance = _TOLERANCE * float(np.abs(d).sum())
    if exact:
        n_patterns = 2**n
        p = _exact_count(d, observed, checked, tolerance) / n_patterns
        free = n - n_zero
        if free == 0:
            min_p = 1.0
        else:
            min_p = (2.0 if checked == "two-sided" else 1.0) / 2.0**free
    else:
        assert rng is not None
        n_patterns = n_resamples
        count = _monte_carlo_count(d, observed, checked, tolerance, rng, n_resamples)
        p = (1 + count) / (1 + n_resamples)
        min_p = 1.0 / (1 + n_resamples)
    return SignFlipResult(
        statistic=observed / n,
        p=float(min(1.0, p)),
        exact=exact,
        n=n,
        n_zero=n_zero,
        n_patterns=n_patterns,
        min_attainable_p=float(min(1.0, min_p)),
        alternative=checked,  # type: ignore[arg-type]
    )


def paired_t_test(
    differences: ArrayLike, *, alternative: str = "two-sided", null: float = 0.0
) -> PairedTResult:
    """Paired t-test on differences a - b, i.e. a one-sample t-test of their mean.

    Args:
        differences: (n,) paired differences, n >= 2.
        alternative: "two-sided" | "greater" | "less".
        null: the mean under the null hypothesis.

    Returns:
        `PairedTResult` (equal to `scipy.stats.ttest_1samp(d, null)` and
        `scipy.stats.ttest_rel(a, b)`).
    """
    d = as_float_vector(differences, "differences", min_size=2)
    checked = check_choice(alternative, "alternative", ALTERNATIVES)
    null = check_real(null, "null")
    n = d.shape[0]
    mean = float(d.mean())
    standard_error = float(d.std(ddof=1) / np.sqrt(n))
    shift = mean - null
    if standard_error > 0:
        t = shift / standard_error
    elif shift != 0:
        t = float(np.copysign(np.inf, shift))
    else:
        t = float("nan")
    df = n - 1
    if checked == "two-sided":
        p = float(2.0 * stats.t.sf(abs(t), df))
    elif checked == "greater":
        p = float(stats.t.sf(t, df))
    else:
        p = float(stats.t.cdf(t, df))
    return PairedTResult(
        statistic=t,
        df=df,
        p=min(1.0, p) if np.isfinite(p) else p,
        mean=mean,
        standard_error=standard_error,
        n=n,
        null=null,
        alternative=checked,  # type: ignore[arg-type]
    )
