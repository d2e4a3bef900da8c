"""Sequential tests: looks at growing data whose false-pass rate over all looks stays at α.

Group-sequential boundaries (Lan and DeMets 1983). Under the null the
standardised statistics Z_k at information fractions 0 < t_1 < ... < t_K <= 1
are those of a Brownian motion S: Z_k = S(t_k) / sqrt(t_k), with independent
increments S(t_k) - S(t_(k-1)) ~ N(theta (t_k - t_(k-1)), t_k - t_(k-1))
(theta = 0 under the null). A spending function alpha(t), increasing from
alpha(0) = 0 to alpha(1) = alpha, gives the upper boundary c_k at look k by

    P(Z_1 < c_1, ..., Z_(k-1) < c_(k-1), Z_k >= c_k) = alpha(t_k) - alpha(t_(k-1)),

so the probability of any crossing is alpha(t_K) <= alpha whatever the number and
spacing of the looks. The probabilities are computed exactly by recursive
numerical integration of the sub-density of S on the continuation region
(Armitage, McPherson and Rowe 1969; Jennison and Turnbull 2000, ch. 19):
Simpson's rule on a grid of step sqrt(t_k - t_(k-1)) / `GRID_PER_SD`, the tails
beyond `TAIL_SD` standard deviations dropped (about 1e-15).

Spending functions (one-sided alpha):
- O'Brien-Fleming type: alpha(t) = 2 - 2 Phi(z_(1-alpha/2) / sqrt(t));
- Pocock type: alpha(t) = alpha log(1 + (e - 1) t).

Futility (beta spending, non-binding): a lower boundary a_k spends beta(t) of
type II error under the drift theta = z_(1-alpha) + z_(1-beta) (the drift at
which the single test at t = 1 has power 1 - beta):
P_theta(a_j < Z_j < c_j for j < k, Z_k <= a_k) = beta(t_k) - beta(t_(k-1)), with
a_k <= c_k and a_K = c_K at the last planned look. The upper boundaries are
computed without the lower ones, so stopping for futility (or ignoring it) can
only lower the false-pass rate.

Open-ended looks: alpha_k = 6 alpha / (pi^2 k^2) sums to alpha over k = 1, 2, ...
(sum 1/k^2 = pi^2/6), so testing look k at level alpha_k keeps P(any false pass)
<= alpha by the union bound, for any number of looks and any dependence between
them. Its cost is power: look 1 tests at 0.608 alpha, look 10 at 0.0061 alpha.

Betting confidence sequence (Waudby-Smith and Ramdas 2024, JRSS-B 86(1),
"Estimating means of bounded random variables by betting", Theorem 3 with the
hedged capital process and the predictable plug-in bets of their eq. (26)):
for x_1, x_2, ... in [0, 1] with conditional mean m,

    K_t(m) = max(theta K+_t(m), (1 - theta) K-_t(m)), theta = 1/2,
    K+_t(m) = prod_(i <= t) (1 + lambda+_i(m) (x_i - m)),
    K-_t(m) = prod_(i <= t) (1 - lambda-_i(m) (x_i - m)),
    lambda_i = sqrt(2 log(2/alpha) / (sigma2_(i-1) i log(1 + i))),
    lambda+_i(m) = min(lambda_i, c / m), lambda-_i(m) = min(lambda_i, c / (1 - m)), c = 1/2,
    mu_i = (1/2 + sum_(j<=i) x_j) / (i + 1),
    sigma2_i = (1/4 + sum_(j<=i) (x_j - mu_j)^2) / (i + 1),

is a nonnegative martingale at the true m, so by Ville's inequality the set
C_t = {m : K_t(m) < 1/alpha} covers m at every t at once with probability
>= 1 - alpha; its running intersection is reported. C_t is computed on a grid
of candidate means (its ends rounded outwards to the grid).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy import optimize, stats

from .validation import FloatArray

SpendingName = Literal["obrien_fleming", "pocock"]
SPENDING_NAMES: tuple[str, ...] = ("obrien_fleming", "pocock")
#: grid points per standard deviation of an increment (12 and 24 agree to 1e-6 on the
#: boundaries of the tests; Jennison and Turnbull's grid uses about 18 on theirs)
GRID_PER_SD = 12
#: the density is integrated over the mean +- this many standard deviations (1e-15 beyond)
TAIL_SD = 8.0
#: a look may spend less than this: no boundary is needed (it cannot be crossed)
_NEGLIGIBLE = 1e-300
_Z_MAX = 38.0


# ---------------------------------------------------------------- spending functions


def _check_alpha(alpha: float, name: str = "alpha") -> float:
    value = float(alpha)
    if not math.isfinite(value) or not 0.0 < value < 1.0:
        raise ValueError(f"{name}: must lie in (0, 1), got {alpha!r}")
    return value


def _check_fractions(fractions: ArrayLike) -> FloatArray:
    t = np.asarray(fractions, dtype=np.float64)
    if t.ndim != 1 or t.size == 0:
        raise ValueError("fractions: must be a non-empty 1-d sequence of information fractions")
    if not np.all(np.isfinite(t)) or np.any(t <= 0.0) or np.any(t > 1.0):
        raise ValueError(f"fractions: each must lie in (0, 1], got {t.tolist()}")
    if np.any(np.diff(t) <= 0.0):
        raise ValueError(f"fractions: must increase strictly, got {t.tolist()}")
    return t


def obrien_fleming_spending(fractions: ArrayLike, alpha: float) -> FloatArray:
    """Lan-DeMets O'Brien-Fleming-type alpha(t) = 2 - 2 Phi(z_(1-alpha/2) / sqrt(t)).

    Args:
        fractions: (K,) information fractions in [0, 1].
        alpha: the one-sided level spent by t = 1.
    Returns:
        (K,) cumulative alpha spent at each fraction.
    """
    a = _check_alpha(alpha)
    t = np.asarray(fractions, dtype=np.float64)
    z = stats.norm.isf(a / 2.0)
    with np.errstate(divide="ignore"):
        return np.where(t > 0.0, 2.0 * stats.norm.sf(z / np.sqrt(np.maximum(t, 1e-300))), 0.0)


def pocock_spending(fractions: ArrayLike, alpha: float) -> FloatArray:
    """Lan-DeMets Pocock-type alpha(t) = alpha log(1 + (e - 1) t); shapes as above."""
    a = _check_alpha(alpha)
    t = np.asarray(fractions, dtype=np.float64)
    return a * np.log1p((math.e - 1.0) * t)


SPENDING: dict[str, Callable[[ArrayLike, float], FloatArray]] = {
    "obrien_fleming": obrien_fleming_spending,
    "pocock": pocock_spending,
}


def spending_function(name: str) -> Callable[[ArrayLike, float], FloatArray]:
    """The spending function called `name` (obrien_fleming | pocock)."""
    if name not in SPENDING:
        raise ValueError(f"spending: must be one of {list(SPENDING_NAMES)}, got {name!r}")
    return SPENDING[name]


def open_ended_alpha(look: int, alpha: float) -> float:
    """alpha_k = 6 alpha / (pi^2 k^2): the level of look k (1, 2, ...) of an open-ended
    sequence of looks; the levels of all looks sum to alpha."""
    a = _check_alpha(alpha)
    if isinstance(look, bool) or not isinstance(look, int | np.integer) or look < 1:
        raise ValueError(f"look: must be an integer >= 1, got {look!r}")
    return 6.0 * a / (math.pi**2 * float(look) ** 2)


# ---------------------------------------------------------------- recursive integration


def _simpson(low: float, high: float, step: float) -> tuple[FloatArray, FloatArray]:
    """Points and Simpson weights over [low, high] with about `step` between points."""
    intervals = max(2, int(math.ceil((high - low) / step)))
    intervals += intervals % 2
    x = np.linspace(low, high, intervals + 1)
    h = (high - low) / intervals
    w = np.full(intervals + 1, 2.0)
    w[1::2] = 4.0
    w[0] = w[-1] = 1.0
    return x, w * h / 3.0


@dataclass
class _State:
    """The sub-density of S(t) on the continuation region: points, weight x density."""

    t: float
    x: FloatArray
    g: FloatArray  # Simpson weight times density (sums to P(continue))


def _exit_up(state: _State | None, t: float, s_bound: float, drift: float) -> float:
    """P(continue to the previous look, S(t) >= s_bound)."""
    if state is None:
        return float(stats.norm.sf((s_bound - drift * t) / math.sqrt(t)))
    d = t - state.t
    return float(np.dot(state.g, stats.norm.sf((s_bound - state.x - drift * d) / math.sqrt(d))))


def _exit_down(state: _State | None, t: float, s_bound: float, drift: float) -> float:
    """P(continue to the previous look, S(t) <= s_bound)."""
    if state is None:
        return float(stats.norm.cdf((s_bound - drift * t) / math.sqrt(t)))
    d = t - state.t
    return float(np.dot(state.g, stats.norm.cdf((s_bound - state.x - drift * d) / math.sqrt(d))))


def _advance(state: _State | None, t: float, low: float, high: float, drift: float) -> _State:
    """The sub-density of S(t) on (low, high) (S-scale bounds; infinite ones cut at the
    tails), given continuation up to the previous look."""
    d = t if state is None else t - state.t
    sd = math.sqrt(d)
    centre_low = drift * t - TAIL_SD * math.sqrt(t)
    centre_high = drift * t + TAIL_SD * math.sqrt(t)
    lo, hi = max(low, centre_low), min(high, centre_high)
    if hi <= lo:  # nothing continues
        x = np.array([lo, lo])
        return _State(t, x, np.zeros(2))
    x, w = _simpson(lo, hi, sd / GRID_PER_SD)
    if state is None:
        density = stats.norm.pdf((x - drift * t) / sd) / sd
    else:
        z = (x[:, None] - state.x[None, :] - drift * d) / sd
        density = (stats.norm.pdf(z) / sd) @ state.g
    return _State(t, x, w * density)


def _z(bound: float) -> float:
    return bound if math.isfinite(bound) else math.copysign(math.inf, bound)


@dataclass(frozen=True)
class CrossingProbabilities:
    """Exit probabilities of given boundaries (shapes (K,)).

    Attributes:
        upper: P(first exit at look k through the upper boundary).
        lower: P(first exit at look k through the lower boundary).
    """

    upper: FloatArray
    lower: FloatArray


def crossing_probabilities(
    fractions: ArrayLike,
    upper: ArrayLike,
    lower: ArrayLike | None = None,
    *,
    drift: float = 0.0,
) -> CrossingProbabilities:
    """Exit probabilities of Z-scale boundaries at looks `fractions` under a drift.

    Args:
        fractions: (K,) information fractions, strictly increasing in (0, 1].
        upper: (K,) upper boundaries on the Z scale (+inf: no upper exit).
        lower: (K,) lower boundaries (-inf or None: none).
        drift: theta, E[S(t)] = theta t (0: the null).
    Returns:
        CrossingProbabilities with (K,) arrays.
    """
    t = _check_fractions(fractions)
    up = np.asarray(upper, dtype=np.float64)
    down = np.full(t.size, -np.inf) if lower is None else np.asarray(lower, dtype=np.float64)
    if up.shape != t.shape or down.shape != t.shape:
        raise ValueError("upper, lower: must have one boundary per fraction")
    state: _State | None = None
    p_up, p_down = np.zeros(t.size), np.zeros(t.size)
    for k, tk in enumerate(t):
        root = math.sqrt(tk)
        s_up, s_down = up[k] * root, down[k] * root
        p_up[k] = _exit_up(state, tk, s_up, drift) if math.isfinite(s_up) else 0.0
        p_down[k] = _exit_down(state, tk, s_down, drift) if math.isfinite(s_down) else 0.0
        state = _advance(state, tk, s_down, s_up, drift)
    return CrossingProbabilities(upper=p_up, lower=p_down)


def _solve_upper(state: _State | None, t: float, target: float, drift: float) -> float:
    """The Z boundary c with P(continue, Z(t) >= c) = target (+inf where target ~ 0)."""
    if target <= _NEGLIGIBLE:
        return math.inf
    root = math.sqrt(t)
    total = _exit_up(state, t, -_Z_MAX * root, drift)
    if target >= total:
        return -math.inf  # everything still running crosses
    return float(
        optimize.brentq(
            lambda c: _exit_up(state, t, c * root, drift) - target,
            -_Z_MAX,
            _Z_MAX,
            xtol=1e-10,
            rtol=1e-12,
        )
    )


def _solve_lower(state: _State | None, t: float, target: float, drift: float) -> float:
    """The Z boundary a with P(continue, Z(t) <= a) = target (-inf where target ~ 0)."""
    if target <= _NEGLIGIBLE:
        return -math.inf
    root = math.sqrt(t)
    total = _exit_down(state, t, _Z_MAX * root, drift)
    if target >= total:
        return math.inf
    return float(
        optimize.brentq(
            lambda a: _exit_down(state, t, a * root, drift) - target,
            -_Z_MAX,
            _Z_MAX,
            xtol=1e-10,
            rtol=1e-12,
        )
    )


@dataclass(frozen=True)
class Futility:
    """Non-binding beta-spending futility: the type II error `beta` spent by `spending`."""

    beta: float
    spending: str = "obrien_fleming"


@dataclass(frozen=True)
class GroupSequentialBoundaries:
    """Lan-DeMets boundaries at the looks made so far (all arrays (K,)).

    Attributes:
        fractions: the information fractions t_k.
        upper: the efficacy boundaries on the Z scale (+inf: this look cannot cross).
        nominal: the one-sided nominal level of each boundary, 1 - Phi(c_k).
        spent: the cumulative alpha spent, alpha(t_k).
        lower: the futility boundaries (-inf where none), or None without futility.
        alpha: the one-sided level; spending: its function's name; drift: theta of
            the futility (None without).
    """

    fractions: FloatArray
    upper: FloatArray
    nominal: FloatArray
    spent: FloatArray
    lower: FloatArray | None
    alpha: float
    spending: str
    drift: float | None


def group_sequential_boundaries(
    fractions: ArrayLike,
    *,
    alpha: float,
    spending: str = "obrien_fleming",
    futility: Futility | None = None,
    final: bool | None = None,
) -> GroupSequentialBoundaries:
    """Lan-DeMets efficacy boundaries (and optional beta-spending futility) at `fractions`.

    Args:
        fractions: (K,) information fractions of the looks so far, strictly increasing
            in (0, 1]; t = 1 is the planned end.
        alpha: one-sided level spent by t = 1.
        spending: obrien_fleming | pocock.
        futility: beta spending for a non-binding lower boundary, or None.
        final: whether the last look is the last planned one (default: t_K = 1); at a
            final look the lower boundary equals the upper.
    Returns:
        GroupSequentialBoundaries.
    """
    t = _check_fractions(fractions)
    a = _check_alpha(alpha)
    spend = spending_function(spending)(t, a)
    increments = np.diff(np.concatenate([[0.0], spend]))
    upper = np.empty(t.size)
    state: _State | None = None
    for k, tk in enumerate(t):
        upper[k] = _solve_upper(state, tk, float(increments[k]), 0.0)
        state = _advance(state, tk, -math.inf, upper[k] * math.sqrt(tk), 0.0)
    lower = None
    drift = None
    if futility is not None:
        b = _check_alpha(futility.beta, "futility.beta")
        drift = float(stats.norm.isf(a) + stats.norm.isf(b))
        beta_spent = spending_function(futility.spending)(t, b)
        beta_increments = np.diff(np.concatenate([[0.0], beta_spent]))
        last = bool(t[-1] >= 1.0) if final is None else final
        lower = np.empty(t.size)
        state = None
        for k, tk in enumerate(t):
            if last and k == t.size - 1:
                lower[k] = upper[k]
            else:
                lower[k] = min(_solve_lower(state, tk, float(beta_increments[k]), drift), upper[k])
            root = math.sqrt(tk)
            state = _advance(state, tk, lower[k] * root, upper[k] * root, drift)
    return GroupSequentialBoundaries(
        fractions=t,
        upper=upper,
        nominal=stats.norm.sf(upper),
        spent=spend,
        lower=lower,
        alpha=a,
        spending=spending,
        drift=drift,
    )


# ---------------------------------------------------------------- betting confidence sequence


@dataclass(frozen=True)
class BettingConfidenceSequence:
    """A confidence sequence for the mean of [0, 1] observations (shapes (n,)).

    Attributes:
        lower, upper: the running-intersection bounds after each observation.
        alpha: the level: all bounds cover the mean at once with prob. >= 1 - alpha.
        grid: the number of candidate means the set was computed on.
    """

    lower: FloatArray
    upper: FloatArray
    alpha: float
    grid: int


def betting_confidence_sequence(
    x: ArrayLike, *, alpha: float, grid: int = 2_000, truncation: float = 0.5
) -> BettingConfidenceSequence:
    """The hedged-capital betting confidence sequence (module docstring).

    Args:
        x: (n,) observations in [0, 1], in the order they arrived.
        alpha: the level (0, 1).
        grid: candidate means in (0, 1) (the set is reported rounded outwards to them).
        truncation: c, the largest fraction of capital bet (0 < c < 1).
    Returns:
        BettingConfidenceSequence.
    """
    values = np.asarray(x, dtype=np.float64)
    if values.ndim != 1 or values.size == 0:
        raise ValueError("x: must be a non-empty 1-d sequence")
    if not np.all(np.isfinite(values)) or np.any(values < 0.0) or np.any(values > 1.0):
        raise ValueError("x: every observation must lie in [0, 1]")
    a = _check_alpha(alpha)
    if isinstance(grid, bool) or not isinstance(grid, int) or grid < 10:
        raise ValueError(f"grid: must be an integer >= 10, got {grid!r}")
    if not 0.0 < truncation < 1.0:
        raise ValueError(f"truncation: must lie in (0, 1), got {truncation!r}")
    n = values.size
    m = (np.arange(grid) + 0.5) / grid  # (grid,) candidate means
    i = np.arange(1, n + 1, dtype=np.float64)
    mu = (0.5 + np.cumsum(values)) / (i + 1.0)
    sigma2 = (0.25 + np.cumsum((values - mu) ** 2)) / (i + 1.0)
    previous = np.concatenate([[0.25], sigma2[:-1]])  # sigma2_(i-1), predictable
    lam = np.sqrt(2.0 * math.log(2.0 / a) / (previous * i * np.log1p(i)))  # (n,)
    lam_plus = np.minimum(lam[:, None], truncation / m[None, :])
    lam_minus = np.minimum(lam[:, None], truncation / (1.0 - m[None, :]))
    step = values[:, None] - m[None, :]
    log_plus = np.cumsum(np.log1p(lam_plus * step), axis=0)
    log_minus = np.cumsum(np.log1p(-lam_minus * step), axis=0)
    log_capital = np.maximum(log_plus, log_minus) + math.log(0.5)
    inside = log_capital < math.log(1.0 / a)  # (n, grid)
    half = 0.5 / grid
    lower = np.empty(n)
    upper = np.empty(n)
    for k in range(n):
        kept = np.flatnonzero(inside[k])
        if kept.size == 0:  # the set is empty at this resolution: the nearest candidate
            nearest = int(np.argmin(log_capital[k]))
            lower[k], upper[k] = m[nearest] - half, m[nearest] + half
        else:
            lower[k], upper[k] = m[kept[0]] - half, m[kept[-1]] + half
    lower = np.maximum.accumulate(np.clip(lower, 0.0, 1.0))
    upper = np.minimum.accumulate(np.clip(upper, 0.0, 1.0))
    upper = np.maximum(upper, lower)
    return BettingConfidenceSequence(lower=lower, upper=upper, alpha=a, grid=grid)


def prefix_fractions(units: Sequence[int], planned: int) -> FloatArray:
    """Information fractions n_k / N of looks at `units` (n_k) of `planned` (N), capped at 1.

    Args:
        units: (K,) units at each look, increasing.
        planned: N > 0.
    Returns:
        (K,) fractions.
    """
    if planned <= 0:
        raise ValueError(f"planned: must be positive, got {planned!r}")
    return np.minimum(np.asarray(units, dtype=np.float64) / float(planned), 1.0)
