"""Units needed by simulation, where no formula holds: a correlation under a cluster,
crossed or shared scheme.

For those designs the variance of a correlation at L levels per key has no closed form:
it has a per-key part that falls as 1 / L and an interaction part that falls as 1 / L^2,
in proportions only the data show (`units_needed.levels_from_standard_error` assumes
the first alone, and so errs towards too many levels). Here the standard error at L
levels is simulated instead, under the claim's own scheme, from the pilot's units: a
simulated design draws L levels of each key with replacement from the pilot's levels
(for shared, L entities used in both roles; for cluster, L clusters; for iid, L units),
exactly as the scheme's bootstrap draws n of n, and the statistic is evaluated on the
units those levels make up (a unit's weight is the product of its levels' counts). The
spread of the statistic over `draws` such designs is its standard error at L.

`simulate_standard_errors` gives that standard error on a fixed grid of sizes (multiples
of the pilot's levels); `levels_by_simulation` finds, by log-log interpolation between
grid points, the fewest levels at which a two-sided level-alpha test of the statistic
reaches the stated power at the stated effect:
power(L) = Phi((effect - z_(1-a/2) b(L)) / se(L)) + Phi((-effect - z_(1-a/2) b(L)) / se(L)),
where the interval's half width is that of the claim's own bootstrap on a design of L
levels (its mean over `INNER_DESIGNS` simulated designs, each bootstrapped as the claim
would be), not the sampling sd: for crossed and shared schemes the two differ at few
levels. Deterministic given the generator; its cost is bounded by the grid
(``len(FACTORS)`` x (`DRAWS` + `INNER_DESIGNS` x `INNER_DRAWS`) weighted correlations on
the pilot's units, whatever the effect).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from .units_needed import MAX_UNITS, UnitsNeeded
from .validation import check_int, check_probability, check_real
from .weighted import weighted_pearson, weighted_spearman
from .weights import ResamplingScheme

#: Simulated sizes, as multiples of the pilot's levels per key.
FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 64.0)
#: Simulated designs per size.
DRAWS = 400
#: The fewest levels a simulated design has (a correlation needs some spread).
MIN_LEVELS = 3
#: Simulated designs per size whose own bootstrap is run, and that bootstrap's draws.
INNER_DESIGNS = 8
INNER_DRAWS = 100


@dataclass(frozen=True)
class SimulatedStandardErrors:
    """The standard error of a statistic at several sizes of the claim's design.

    Attributes:
        kind: the scheme ("iid", "cluster", "crossed", "shared").
        pilot_levels: the pilot's levels per key (its units for iid), one per key.
        levels: the simulated levels of the first key at each size, increasing.
        standard_errors: the statistic's sd over `draws` designs at each size (same length).
        bootstrap_errors: at each size, the mean over `inner_designs` of those designs of
            the standard error the claim's own bootstrap reports on one design (the width
            its interval decides with; for crossed and shared schemes it exceeds the
            sampling sd at few levels, since the pigeonhole bootstrap counts the interaction
            term more than once).
        draws: designs simulated per size.
    """

    kind: str
    pilot_levels: tuple[int, ...]
    levels: tuple[int, ...]
    standard_errors: tuple[float, ...]
    bootstrap_errors: tuple[float, ...]
    draws: int

    def as_dict(self) -> dict[str, object]:
        return {
            "kind": self.kind,
            "pilot_levels": list(self.pilot_levels),
            "levels": list(self.levels),
            "standard_errors": list(self.standard_errors),
            "bootstrap_errors": list(self.bootstrap_errors),
            "draws": self.draws,
        }


def _level_counts(levels: int, n_levels: int, b: int, rng: np.random.Generator) -> np.ndarray:
    """(b, n_levels) counts of `levels` draws with replacement from n_levels levels."""
    picks = rng.integers(0, n_levels, size=(b, levels))
    picks += np.arange(b, dtype=np.int64)[:, np.newaxis] * n_levels
    return np.bincount(picks.ravel(), minlength=b * n_levels).reshape(b, n_levels)


def _key_sizes(scheme: ResamplingScheme) -> tuple[int, ...]:
    """The sets levels are drawn from: units (iid), clusters, each key's levels (crossed),
    or the one entity set (shared)."""
    if scheme.kind == "iid":
        return (scheme.n_units,)
    if scheme.kind in ("cluster", "shared"):
        return (scheme.n_levels[0],)
    if scheme.kind == "crossed":
        return tuple(scheme.n_levels)
    raise ValueError(f"scheme: no design simulation for a {scheme.kind} scheme")


def _unit_weights(scheme: ResamplingScheme, counts: Sequence[np.ndarray]) -> np.ndarray:
    """(b, n) unit weights from per-set level counts (b, L_k): a unit's weight is the
    product of its levels' counts."""
    if scheme.kind == "iid":
        return counts[0]
    if scheme.kind == "cluster":
        return np.take(counts[0], scheme.codes[0], axis=1)
    if scheme.kind == "shared":
        return np.take(counts[0], scheme.codes[0], axis=1) * np.take(
            counts[0], scheme.codes[1], axis=1
        )
    return np.take(counts[0], scheme.codes[0], axis=1) * np.take(counts[1], scheme.codes[1], axis=1)


def _design_counts(
    scheme: ResamplingScheme, factor: float, b: int, rng: np.random.Generator
) -> list[np.ndarray]:
    return [
        _level_counts(max(MIN_LEVELS, round(factor * size)), size, b, rng)
        for size in _key_sizes(scheme)
    ]


def design_weights(
    scheme: ResamplingScheme, factor: float, b: int, rng: np.random.Generator
) -> np.ndarray:
    """(b, n) unit weights of b designs with `factor` times the pilot's levels per key."""
    return _unit_weights(scheme, _design_counts(scheme, factor, b, rng))


def _rebootstrap(
    counts: Sequence[np.ndarray], design: int, b: int, rng: np.random.Generator
) -> list[np.ndarray]:
    """(b, L_k) counts of the scheme's own bootstrap of simulated design `design`: its
    drawn levels (with their multiplicities) drawn again, as many, with replacement."""
    out = []
    for table in counts:
        drawn = np.repeat(np.arange(table.shape[1]), table[design])
        picks = drawn[rng.integers(0, drawn.size, size=(b, drawn.size))]
        picks += np.arange(b, dtype=np.int64)[:, np.newaxis] * table.shape[1]
        out.append(
            np.bincount(picks.ravel(), minlength=b * table.shape[1]).reshape(b, table.shape[1])
        )
    return out


def _pilot_levels(scheme: ResamplingScheme) -> tuple[int, ...]:
    if scheme.kind == "iid":
        return (scheme.n_units,)
    if scheme.kind == "shared":
        return (scheme.n_levels[0],)
    return tuple(scheme.n_levels)


def simulate_standard_errors(
    x: np.ndarray,
    y: np.ndarray,
    scheme: ResamplingScheme,
    *,
    metric: str,
    rng: np.random.Generator,
    draws: int = DRAWS,
    factors: Sequence[float] = FACTORS,
    inner_designs: int = INNER_DESIGNS,
    inner_draws: int = INNER_DRAWS,
) -> SimulatedStandardErrors:
    """The sd of corr(x, y) over `draws` simulated designs at each of `factors` times the
    pilot's levels, and the bootstrap standard error on `inner_designs` of them
    (`inner_draws` draws each) (module docstring); x, y of shape (n,), `scheme` over
    those n units."""
    if metric not in ("pearson", "spearman"):
        raise ValueError(f"metric must be pearson or spearman, got {metric!r}")
    draws = check_int(draws, "draws", minimum=20)
    inner_designs = check_int(inner_designs, "inner_designs", minimum=1)
    inner_draws = check_int(inner_draws, "inner_draws", minimum=20)
    correlate = weighted_spearman if metric == "spearman" else weighted_pearson
    pilot = _pilot_levels(scheme)
    levels: list[int] = []
    errors: list[float] = []
    boot_errors: list[float] = []
    for factor in sorted(factors):
        size = max(MIN_LEVELS, round(factor * pilot[0]))
        if levels and size <= levels[-1]:
            continue
        counts = _design_counts(scheme, factor, draws, rng)
        values = correlate(x, y, _unit_weights(scheme, counts)).values
        finite = values[np.isfinite(values)]
        if finite.size < 0.9 * draws:  # too many designs without spread: not a size to use
            continue
        inner = []
        for design in range(min(inner_designs, draws)):
            again = correlate(
                x, y, _unit_weights(scheme, _rebootstrap(counts, design, inner_draws, rng))
            )
            kept = again.values[np.isfinite(again.values)]
            if kept.size >= 0.9 * inner_draws:
                inner.append(float(np.std(kept, ddof=1)))
        if not inner:
            continue
        levels.append(size)
        errors.append(float(np.std(finite, ddof=1)))
        boot_errors.append(float(np.mean(inner)))
    return SimulatedStandardErrors(
        scheme.kind, pilot, tuple(levels), tuple(errors), tuple(boot_errors), draws
    )


def _power(effect: float, se: float, boot_se: float, alpha: float) -> float:
    """P(the interval excludes 0): the estimate ~ N(effect, se^2), the interval's half
    width z * boot_se."""
    z = float(stats.norm.ppf(1.0 - alpha / 2.0))
    return float(
        stats.norm.cdf((effect - z * boot_se) / se) + stats.norm.cdf((-effect - z * boot_se) / se)
    )


def _interpolated(levels: Sequence[int], values: Sequence[float], at: float) -> float:
    """`values` at `at` levels, linear in log-log between the grid's sizes."""
    i = max(1, min(len(levels) - 1, int(np.searchsorted(levels, at))))
    x0, x1 = math.log(levels[i - 1]), math.log(levels[i])
    y0, y1 = math.log(values[i - 1]), math.log(values[i])
    return math.exp(y0 + (math.log(at) - x0) * (y1 - y0) / (x1 - x0))


def levels_by_simulation(
    effect: float,
    simulated: SimulatedStandardErrors,
    *,
    alpha: float = 0.05,
    power: float = 0.8,
) -> UnitsNeeded:
    """The fewest levels of the first key (each key scaled alike) with `power` at `effect`,
    from the simulated standard errors (log-log interpolation between sizes; "more than"
    the largest simulated size, capped, where even that falls short)."""
    delta = abs(check_real(effect, "effect"))
    if not 0 < delta < 1:
        raise ValueError(f"effect: a correlation's magnitude must lie in (0, 1), got {effect}")
    alpha = check_probability(alpha, "alpha")
    power = check_probability(power, "power")
    levels = simulated.levels
    if len(levels) < 2 or not (
        len(levels) == len(simulated.standard_errors) == len(simulated.bootstrap_errors)
    ):
        raise ValueError("simulated: fewer than two design sizes had a defined correlation")

    def reaches(at: int) -> bool:
        se = _interpolated(levels, simulated.standard_errors, at)
        boot = _interpolated(levels, simulated.bootstrap_errors, at)
        return _power(delta, se, boot, alpha) >= power

    if reaches(levels[0]):
        return UnitsNeeded(levels[0], delta, alpha, power, "simulation")
    if not reaches(levels[-1]):
        return UnitsNeeded(
            min(levels[-1], MAX_UNITS), delta, alpha, power, "simulation", capped=True
        )
    low, high = levels[0], levels[-1]  # reaches(high), not reaches(low)
    while high - low > 1:
        middle = (low + high) // 2
        if reaches(middle):
            high = middle
        else:
            low = middle
    return UnitsNeeded(high, delta, alpha, power, "simulation")
