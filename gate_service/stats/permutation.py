"""Permutation test of a correlation, conditional on the observed values (the event count).

Under the null that x and y are independent over exchangeable (iid) units,
every pairing of the observed y values with the observed x values is equally
likely. Pearson's r (Spearman's: Pearson's of mid-ranks) is an increasing
affine function of T = sum_i a_i b_i, a and b the two variables (or their
mid-ranks), because both margins are fixed by the permutation; so the test
counts permutations with T* at least as extreme as T:

- "greater": #{T* >= T}; "less": #{T* <= T}; two-sided: 2 min(greater, less),
  capped at 1.
- Exact where y takes two values and C(n, k) <= `max_exact` (k the count of
  the rarer value): every choice of the k event units, p = count / C(n, k).
  This is the conditional test given the event count: a Fisher-type exact
  test of the correlation with a binary outcome.
- Exact over all n! pairings where y is not binary, ``max_pairings`` > 0 and
  n! <= ``max_pairings`` (off by default): p = count / n!, as
  ``scipy.stats.permutation_test(..., permutation_type="pairings")`` with every
  permutation listed.
- Otherwise Monte Carlo: `n_resamples` permutations of y from `rng`,
  p = (1 + count) / (1 + n_resamples) (the observed pairing counts once),
  valid at any n.
- "At least as extreme" allows a tolerance of 1e-12 * sum|a_i b_i|.
- min_attainable_p (one-sided): exact 1 / C(n, k) for a binary y (the
  single most extreme choice of events), 1 / n! over all pairings (ties can make the
  attainable p larger), Monte Carlo 1 / (1 + n_resamples).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import chain, combinations, permutations

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from .validation import FloatArray, as_float_vector, check_choice, check_generator, check_int

MAX_EXACT = 20_000
_TOLERANCE = 1e-12
_BLOCK = 2_000


@dataclass(frozen=True)
class PermutationResult:
    """A permutation test of corr(x, y) (formulas in the module docstring).

    Attributes:
        statistic: the correlation at unit weights.
        p_greater, p_less, p_two_sided: the p-values.
        exact: True for full enumeration (of the event sets, or of all n! pairings).
        n: units. events: the count of y's rarer value (None unless y is binary).
        n_permutations: the arrangements counted (C(n, k) or n! exact, else the draws).
        min_attainable_p: the smallest one-sided p this n and event count allow.
    """

    statistic: float
    p_greater: float
    p_less: float
    p_two_sided: float
    exact: bool
    n: int
    events: int | None
    n_permutations: int
    min_attainable_p: float


def _scores(values: FloatArray, kind: str) -> FloatArray:
    return stats.rankdata(values) if kind == "spearman" else values


def permutation_correlation_test(
    x: ArrayLike,
    y: ArrayLike,
    *,
    kind: str = "pearson",
    rng: np.random.Generator,
    n_resamples: int = 10_000,
    max_exact: int = MAX_EXACT,
    max_pairings: int = 0,
) -> PermutationResult:
    """Permutation test of the correlation of x (n,) and y (n,), conditional on both margins.

    Raises:
        ValueError: unequal lengths, fewer than 3 units, a constant variable,
            an unknown kind, or a bad count.
    """
    a = as_float_vector(x, "x")
    b = as_float_vector(y, "y")
    check_choice(kind, "kind", ("pearson", "spearman"))
    check_generator(rng, "rng")
    check_int(n_resamples, "n_resamples", minimum=1)
    check_int(max_exact, "max_exact", minimum=0)
    check_int(max_pairings, "max_pairings", minimum=0)
    if a.shape != b.shape:
        raise ValueError(f"y: length {b.shape[0]} differs from x's {a.shape[0]}")
    n = a.shape[0]
    if n < 3:
        raise ValueError(f"x: a permutation test needs at least 3 units, got {n}")
    if float(a.min()) == float(a.max()) or float(b.min()) == float(b.max()):
        raise ValueError("x, y: a constant variable has no correlation")
    sa, sb = _scores(a, kind), _scores(b, kind)
    sa = sa - sa.mean()
    statistic = float(np.corrcoef(sa, sb)[0, 1])
    observed = float(sa @ sb)
    tolerance = _TOLERANCE * float(np.abs(sa * sb).sum())
    levels = np.unique(sb)
    events: int | None = None
    if levels.size == 2:
        high = sb == levels[1]
        events = int(min(high.sum(), n - high.sum()))
    if events is not None and math.comb(n, events) <= max_exact:
        rare = levels[1] if int((sb == levels[1]).sum()) == events else levels[0]
        other = levels[0] if rare == levels[1] else levels[1]
        # T = other * sum(sa) + (rare - other) * sum of sa over the event set; sum(sa) = 0
        step = float(rare - other)
        sets = math.comb(n, events)
        chosen = np.fromiter(
            chain.from_iterable(combinations(range(n), events)),
            dtype=np.int64,
            count=sets * events,
        ).reshape(sets, events)
        totals = sa[chosen].sum(axis=1)
        t_star = step * totals
        count = t_star.size
        greater = int(np.count_nonzero(t_star >= observed - tolerance)) / count
        less = int(np.count_nonzero(t_star <= observed + tolerance)) / count
        minimum = 1.0 / count
        exact = True
    elif events is None and math.factorial(n) <= max_pairings:
        orders = np.fromiter(
            chain.from_iterable(permutations(range(n))),
            dtype=np.int64,
            count=math.factorial(n) * n,
        ).reshape(-1, n)
        t_star = sb[orders] @ sa
        count = t_star.size
        greater = int(np.count_nonzero(t_star >= observed - tolerance)) / count
        less = int(np.count_nonzero(t_star <= observed + tolerance)) / count
        minimum = 1.0 / count
        exact = True
    else:
        hits_g = hits_l = 0
        done = 0
        while done < n_resamples:
            size = min(_BLOCK, n_resamples - done)
            order = rng.permuted(np.tile(np.arange(n), (size, 1)), axis=1)
            t_star = sb[order] @ sa
            hits_g += int(np.count_nonzero(t_star >= observed - tolerance))
            hits_l += int(np.count_nonzero(t_star <= observed + tolerance))
            done += size
        count = n_resamples
        greater = (1 + hits_g) / (1 + n_resamples)
        less = (1 + hits_l) / (1 + n_resamples)
        minimum = 1.0 / (1 + n_resamples)
        exact = False
    return PermutationResult(
        statistic=statistic,
        p_greater=float(greater),
        p_less=float(less),
        p_two_sided=float(min(1.0, 2.0 * min(greater, less))),
        exact=exact,
        n=n,
        events=events,
        n_permutations=count,
        min_attainable_p=float(minimum),
    )
