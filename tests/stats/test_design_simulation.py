"""Units needed by simulation (crossed, shared and cluster correlations): exact small
cases, and the promised power checked by simulation at three designs."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest

from gate_service.stats.bootstrap import BootstrapOptions, bootstrap_correlation
from gate_service.stats.design_simulation import (
    SimulatedStandardErrors,
    design_weights,
    levels_by_simulation,
    simulate_standard_errors,
)
from gate_service.stats.weights import make_scheme


def test_a_design_draws_levels_per_key_and_weights_units_by_their_product() -> None:
    # 2 x 3 crossed units; at factor 2 each design draws 4 first-key and 6 second-key levels
    first = np.array([0, 0, 0, 1, 1, 1])
    second = np.array([0, 1, 2, 0, 1, 2])
    scheme = make_scheme("crossed", [first, second])
    weights = design_weights(scheme, 2.0, 50, np.random.default_rng(0))
    assert weights.shape == (50, 6)
    # the first key's counts sum to 4 and the second's to 6, so all weights sum to 24
    assert (weights.sum(axis=1) == 24).all()
    shared = make_scheme("shared", [np.array([0, 1, 2, 0]), np.array([1, 2, 0, 2])])
    counts = design_weights(shared, 1.0, 10, np.random.default_rng(1))
    assert counts.shape == (10, 4)


def test_the_same_seed_gives_the_same_simulation() -> None:
    rng = np.random.default_rng(5)
    codes = np.repeat(np.arange(10), 4)
    x, y = rng.standard_normal(40), rng.standard_normal(40)
    scheme = make_scheme("cluster", [codes])
    one = simulate_standard_errors(x, y, scheme, metric="pearson", rng=np.random.default_rng(3))
    two = simulate_standard_errors(x, y, scheme, metric="pearson", rng=np.random.default_rng(3))
    assert one == two
    assert list(one.levels) == sorted(set(one.levels)) and one.pilot_levels == (10,)
    # more levels, less spread
    assert one.standard_errors[0] > one.standard_errors[-1]


def test_levels_by_interpolation_between_simulated_sizes() -> None:
    # se falls as 1 / sqrt(levels) exactly: the answer is the iid normal formula's
    z = 1.959963984540054 + 0.8416212335729143
    errors = tuple(1 / math.sqrt(n) for n in (10, 20, 40, 80))
    # the bootstrap's standard error equal to the sampling sd: the normal power formula
    simulated = SimulatedStandardErrors("cluster", (10,), (10, 20, 40, 80), errors, errors, 400)
    needed = levels_by_simulation(0.4, simulated)
    assert needed.method == "simulation" and not needed.capped
    # (z / 0.4)^2 = 49.06, and the other tail adds a hair of power: 49 or 50
    assert needed.units in (49, 50)
    assert levels_by_simulation(0.9, simulated).units == 10  # reached at the smallest size
    capped = levels_by_simulation(0.01, simulated)
    assert capped.capped and capped.units == 80
    with pytest.raises(ValueError, match="effect"):
        levels_by_simulation(1.0, simulated)
    assert z > 0
    # a bootstrap that reports a wider interval than the sampling sd needs more levels
    wider = SimulatedStandardErrors(
        "crossed", (10, 10), (10, 20, 40, 80), errors, tuple(1.2 * e for e in errors), 400
    )
    assert levels_by_simulation(0.4, wider).units > needed.units


def test_bad_input_names_the_parameter() -> None:
    scheme = make_scheme("iid", n=5)
    x = np.arange(5.0)
    with pytest.raises(ValueError, match="metric"):
        simulate_standard_errors(x, x, scheme, metric="kendall", rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="draws"):
        simulate_standard_errors(
            x, x, scheme, metric="pearson", rng=np.random.default_rng(0), draws=1
        )


# The power check: a population with a planted correlation `rho` between x and y, whose
# units share level effects (so iid formulas do not hold); a pilot of it gives the
# simulated standard errors, they give the levels for 80% power at rho, and fresh designs
# of that many levels are then decided as a claim is (the percentile interval of the
# gate's own bootstrap under the design's scheme, n_boot draws, excludes 0).
REPS = 500
#: Levels per key of the pilot: enough that its variance split is near the design's
PILOT = 64
#: Pilots whose simulated standard errors are averaged (the test's docstring says why).
PILOTS = 8
N_BOOT = 300
Design = Callable[[np.random.Generator, int], tuple[np.ndarray, np.ndarray, str, list[np.ndarray]]]


def _components(rng: np.random.Generator, n: int, share: float) -> np.ndarray:
    return math.sqrt(share) * rng.standard_normal(n)


def _pair(
    rng: np.random.Generator, level_x: np.ndarray, level_y: np.ndarray, n: int, beta: float
) -> tuple[np.ndarray, np.ndarray]:
    x = level_x + math.sqrt(0.4) * rng.standard_normal(n)
    y = beta * x + level_y + math.sqrt(0.4) * rng.standard_normal(n)
    return x, y


def crossed(
    rng: np.random.Generator, levels: int
) -> tuple[np.ndarray, np.ndarray, str, list[np.ndarray]]:
    grid = np.meshgrid(np.arange(levels), np.arange(levels), indexing="ij")
    first, second = grid[0].ravel(), grid[1].ravel()
    level_x = _components(rng, levels, 0.3)[first] + _components(rng, levels, 0.3)[second]
    level_y = _components(rng, levels, 0.3)[first] + _components(rng, levels, 0.3)[second]
    x, y = _pair(rng, level_x, level_y, first.size, BETA)
    return x, y, "crossed", [first, second]


def shared(
    rng: np.random.Generator, levels: int
) -> tuple[np.ndarray, np.ndarray, str, list[np.ndarray]]:
    source, target = np.meshgrid(np.arange(levels), np.arange(levels), indexing="ij")
    off = source != target
    source, target = source[off], target[off]
    level_x = _components(rng, levels, 0.3)[source] + _components(rng, levels, 0.3)[target]
    level_y = _components(rng, levels, 0.3)[source] + _components(rng, levels, 0.3)[target]
    x, y = _pair(rng, level_x, level_y, source.size, BETA)
    return x, y, "shared", [source, target]


def cluster(
    rng: np.random.Generator, levels: int
) -> tuple[np.ndarray, np.ndarray, str, list[np.ndarray]]:
    codes = np.repeat(np.arange(levels), 8)
    level_x = _components(rng, levels, 0.6)[codes]
    level_y = _components(rng, levels, 0.6)[codes]
    x, y = _pair(rng, level_x, level_y, codes.size, BETA)
    return x, y, "cluster", [codes]


BETA = 0.29
#: corr(x, y) of the population: var(x) = 1 in every design, var(y) = BETA^2 + 1
RHO = BETA / math.sqrt(BETA**2 + 1.0)


# Seen (2026-12-22): crossed plans 21 levels, power 0.816; shared 21 entities, 0.772;
# cluster 40 clusters, 0.808 (500 designs each; binomial se 0.018). With pilot 0's
# bootstrap widths alone (the earlier form of this check) shared planned 24, at 0.858.
@pytest.mark.slow  # about 60 s for the three
@pytest.mark.parametrize(
    "design",
    [crossed, shared, cluster],
    ids=lambda d: d.__name__,
)
def test_the_promised_power_holds_within_five_points(design: Design) -> None:
    rng = np.random.default_rng(28)
    # the design's simulated standard errors and bootstrap widths: their means over PILOTS
    # pilots. One pilot's variance split is itself an estimate (about 9% off at 64 levels,
    # which moves the power of its plan by about 0.07 either way), and its bootstrap width
    # at the smallest sizes is the mean over only INNER_DESIGNS designs (at 16 shared
    # entities, re-seeding one pilot moves it by 8%, its sampling sd by 3%); the promise
    # checked here is the method's, as for the pilot standard error of the cluster formula
    # in test_units_needed.py, not one pilot's luck
    curves = []
    for pilot in range(PILOTS):
        x, y, kind, codes = design(rng, PILOT)
        curves.append(
            simulate_standard_errors(
                x,
                y,
                make_scheme(kind, codes),
                metric="pearson",
                rng=np.random.default_rng([7, pilot]),
            )
        )
    assert len({curve.levels for curve in curves}) == 1
    simulated = replace(
        curves[0],
        **{
            field: tuple(np.mean([getattr(c, field) for c in curves], axis=0).tolist())
            for field in ("standard_errors", "bootstrap_errors")
        },
    )
    needed = levels_by_simulation(RHO, simulated)
    assert not needed.capped and needed.units != PILOT, needed  # another size than the pilot
    hits = 0
    for _ in range(REPS):
        x, y, kind, codes = design(rng, needed.units)
        result = bootstrap_correlation(
            x,
            y,
            make_scheme(kind, codes),
            kind="pearson",
            options=BootstrapOptions(rng=np.random.default_rng(rng.integers(2**63)), n_boot=N_BOOT),
        )
        hits += result.ci[0] > 0.0
    rate = hits / REPS
    assert abs(rate - 0.8) <= 0.05, (kind, needed.units, rate)
