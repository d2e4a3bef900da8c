"""The median of paired differences: the exact sign test and its distribution-free interval.

For n iid differences from any continuous distribution with median m, the signs of
d_i - m are fair coin flips, whatever the distribution's shape. Hence:

- the sign test of m = 0: K = #{d_i > 0} among the n' nonzero differences (zeros are
  dropped, the usual convention), two-sided p = min(1, 2 min(P(B <= K), P(B >= K))),
  B ~ Binomial(n', 1/2) (`scipy.stats.binomtest`, two-sided, which for p = 1/2 is the
  same);
- the interval [d_(k), d_(n-k+1)] of the sorted differences covers m with probability
  1 - 2 P(B_n <= k - 1), B_n ~ Binomial(n, 1/2); `median_test` takes the largest k whose
  coverage is at least ``1 - alpha`` (the achieved coverage is reported). Where even
  k = 1 falls short (2^(1-n) > alpha: n <= 5 at 0.05) there is no such interval;
- the mde: the sign test's exact power against a shift of a normal sample with sd
  ``sd`` (the chance of a positive difference is Phi(delta / sd)), solved for 80%.

No symmetry is assumed, so a skewed sample keeps the level (issue 25 #4): the mean's t
interval and sign-flip test passed 0.149 of lognormal nulls at n = 10 (nominal 0.025).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import optimize, stats

from .validation import as_float_vector, check_probability


@dataclass(frozen=True)
class MedianResult:
    """The median of the differences, its sign test and its order-statistic interval.

    Attributes:
        median: the sample median.
        ci: (low, high), the order-statistic interval; None where n is too small.
        coverage: its exact coverage, 1 - 2 P(B_n <= k - 1) (>= 1 - alpha); None with ci.
        k: the interval's order statistics are the k-th from each end; None with ci.
        p: the two-sided sign-test p (zeros dropped).
        positive, nonzero: the positive differences, and the nonzero ones the test uses.
        smallest_p: the smallest two-sided p n' nonzero differences can give, 2^(1-n').
    """

    median: float
    ci: tuple[float, float] | None
    coverage: float | None
    k: int | None
    p: float
    positive: int
    nonzero: int
    smallest_p: float


def median_test(differences: ArrayLike, *, alpha: float = 0.05) -> MedianResult:
    """The sign test and the level-(1 - alpha) interval of the median of (n,) differences."""
    d = as_float_vector(differences, "differences")
    alpha = check_probability(alpha, "alpha")
    n = int(d.size)
    ordered = np.sort(d)
    positive = int(np.count_nonzero(d > 0.0))
    nonzero = int(np.count_nonzero(d != 0.0))
    p = float(stats.binomtest(positive, nonzero, 0.5).pvalue) if nonzero else 1.0
    k = _order(n, alpha)
    ci = coverage = None
    if k is not None:
        ci = (float(ordered[k - 1]), float(ordered[n - k]))
        coverage = 1.0 - 2.0 * float(stats.binom.cdf(k - 1, n, 0.5))
    return MedianResult(
        median=float(np.median(d)),
        ci=ci,
        coverage=coverage,
        k=k,
        p=min(1.0, p),
        positive=positive,
        nonzero=nonzero,
        smallest_p=min(1.0, 2.0 ** (1 - nonzero)) if nonzero else 1.0,
    )


def _order(n: int, alpha: float) -> int | None:
    """The largest k with 1 - 2 P(B_n <= k - 1) >= 1 - alpha; None if not even k = 1."""
    tails = 2.0 * stats.binom.cdf(np.arange(n // 2), n, 0.5)  # k - 1 = 0 .. n // 2 - 1
    fits = np.flatnonzero(tails <= alpha)  # increasing in k: the fitting ks are a prefix
    return int(fits[-1]) + 1 if fits.size else None


def median_power(n: int, sd: float, *, alpha: float = 0.05, power: float = 0.8) -> float | None:
    """The shift delta of a normal sample (sd ``sd``) that the two-sided sign test and the
    interval (`median_test`, no zeros) both detect with probability ``power``; None where
    no shift can be detected (n too small)."""
    alpha = check_probability(alpha, "alpha")
    power = check_probability(power, "power")
    k = _order(n, alpha)
    if k is None or not sd > 0.0:
        return None
    # the interval lies above 0 iff at least n - k + 1 differences are positive; the
    # two-sided test rejects iff at least c are, c the least with 2 P(B >= c) < alpha
    c = next((c for c in range(n + 1) if 2.0 * float(stats.binom.sf(c - 1, n, 0.5)) < alpha), None)
    if c is None:
        return None
    needed = max(n - k + 1, c)

    def shortfall(q: float) -> float:
        return float(stats.binom.sf(needed - 1, n, q)) - power

    if shortfall(1.0 - 1e-12) < 0.0:
        return None
    q = optimize.brentq(shortfall, 0.5, 1.0 - 1e-12, xtol=1e-14)
    return float(sd * stats.norm.ppf(q)) if math.isfinite(q) else None
