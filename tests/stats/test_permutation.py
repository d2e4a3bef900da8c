"""The permutation test of a correlation against exact enumeration and scipy.stats.permutation_test."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from gate_service.stats import permutation_correlation_test


def _scipy(x: np.ndarray, y: np.ndarray, kind: str, alternative: str) -> float:
    def statistic(a: np.ndarray) -> float:
        if kind == "spearman":
            return float(stats.spearmanr(a, y).statistic)
        return float(stats.pearsonr(a, y).statistic)

    result = stats.permutation_test(
        (x,), statistic, permutation_type="pairings", alternative=alternative,
        n_resamples=math.factorial(x.size),
    )
    return float(result.pvalue)


def test_one_event_by_hand() -> None:
    # the single event sits at the largest x: 1 of the 4 event positions is as extreme
    result = permutation_correlation_test(
        [1.0, 2.0, 3.0, 4.0], [0.0, 0.0, 0.0, 1.0], rng=np.random.default_rng(0)
    )
    assert result.exact and result.events == 1 and result.n_permutations == 4
    assert result.p_greater == pytest.approx(0.25) and result.p_less == pytest.approx(1.0)
    assert result.p_two_sided == pytest.approx(0.5)
    assert result.min_attainable_p == pytest.approx(0.25)


@pytest.mark.parametrize("kind", ["pearson", "spearman"])
@pytest.mark.parametrize("events", [1, 2, 3])
def test_binary_outcome_exact_equals_scipy_full_enumeration(kind: str, events: int) -> None:
    rng = np.random.default_rng(events)
    x = rng.normal(size=6)
    y = np.zeros(6)
    y[rng.choice(6, events, replace=False)] = 1.0
    result = permutation_correlation_test(x, y, kind=kind, rng=np.random.default_rng(0))
    assert result.exact and result.n_permutations == math.comb(6, events)
    for alternative, p in (("greater", result.p_greater), ("less", result.p_less)):
        # scipy.stats.permutation_test (pairings over all 6! orders, tolerant comparison)
        assert p == pytest.approx(_scipy(x, y, kind, alternative), abs=1e-12)
    assert result.statistic == pytest.approx(
        stats.spearmanr(x, y).statistic if kind == "spearman" else stats.pearsonr(x, y).statistic
    )


def test_monte_carlo_agrees_with_scipy_exact_within_its_error() -> None:
    rng = np.random.default_rng(5)
    x, y = rng.normal(size=6), rng.normal(size=6) + 0.4 * np.arange(6)
    result = permutation_correlation_test(
        x, y, rng=np.random.default_rng(1), n_resamples=100_000
    )
    assert not result.exact
    expected = _scipy(x, y, "pearson", "greater")
    # binomial sd of a 100,000-draw estimate is at most 0.0016
    assert abs(result.p_greater - expected) < 0.007
    assert result.min_attainable_p == pytest.approx(1 / 100_001)


def test_deterministic_for_one_seed() -> None:
    rng = np.random.default_rng(2)
    x, y = rng.normal(size=30), rng.normal(size=30)
    first = permutation_correlation_test(x, y, rng=np.random.default_rng(3), n_resamples=5000)
    again = permutation_correlation_test(x, y, rng=np.random.default_rng(3), n_resamples=5000)
    assert first == again


@pytest.mark.parametrize(
    ("x", "y", "message"),
    [
        ([1.0, 2.0], [0.0, 1.0], "at least 3 units"),
        ([1.0, 2.0, 3.0], [1.0, 1.0, 1.0], "constant"),
        ([1.0, 2.0, 3.0], [1.0, 2.0], "length 2"),
    ],
)
def test_bad_input_names_the_problem(x: list[float], y: list[float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        permutation_correlation_test(x, y, rng=np.random.default_rng(0))


def test_all_pairings_by_hand() -> None:
    # y's ranks [1, 2, 4, 3]: Spearman 1 - 6 * 2 / 60 = 0.8; of the 24 pairings the identity
    # (1.0) and the 3 adjacent swaps (sum d^2 = 2, 0.8) reach it: p_greater = 4 / 24
    result = permutation_correlation_test(
        [1.0, 2.0, 3.0, 4.0],
        [10.0, 20.0, 40.0, 30.0],
        kind="spearman",
        rng=np.random.default_rng(0),
        max_pairings=24,
    )
    assert result.exact and result.events is None and result.n_permutations == 24
    assert result.statistic == pytest.approx(0.8)
    assert result.p_greater == pytest.approx(4 / 24) and result.p_less == pytest.approx(23 / 24)
    assert result.p_two_sided == pytest.approx(8 / 24)
    assert result.min_attainable_p == pytest.approx(1 / 24)


@pytest.mark.parametrize("kind", ["pearson", "spearman"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_all_pairings_equal_scipy_full_enumeration(kind: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    x = rng.normal(size=6)
    y = rng.normal(size=6) + 0.5 * seed * x
    result = permutation_correlation_test(
        x, y, kind=kind, rng=np.random.default_rng(0), max_pairings=math.factorial(7)
    )
    assert result.exact and result.n_permutations == math.factorial(6)
    for alternative, p in (("greater", result.p_greater), ("less", result.p_less)):
        assert p == pytest.approx(_scipy(x, y, kind, alternative), abs=1e-12)


def test_pairings_beyond_the_limit_are_drawn() -> None:
    rng = np.random.default_rng(4)
    x, y = rng.normal(size=8), rng.normal(size=8)
    result = permutation_correlation_test(
        x, y, kind="spearman", rng=np.random.default_rng(0), max_pairings=math.factorial(7)
    )
    assert not result.exact and result.n_permutations == 10_000
