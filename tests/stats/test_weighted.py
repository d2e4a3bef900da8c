"""Weighted statistics against the plain statistic of the expanded resample."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from gate_service.stats import (
    correlation_difference_statistic,
    correlation_statistic,
    draw_weights,
    make_scheme,
    mean_statistic,
    paired_difference_statistic,
    weighted_mean,
    weighted_pearson,
    weighted_spearman,
)

FAST = settings(max_examples=50, deadline=None, database=None)


def _expanded(weights: np.ndarray, *columns: np.ndarray) -> list[np.ndarray]:
    return [np.repeat(column, weights) for column in columns]


def _draws(n: int, b: int, seed: int) -> np.ndarray:
    return draw_weights(make_scheme("iid", n=n), n_boot=b, rng=np.random.default_rng(seed))


def test_spearman_equals_spearmanr_of_the_expanded_resample_with_ties() -> None:
    rng = np.random.default_rng(0)
    n = 60
    x = rng.integers(0, 6, n).astype(float)  # heavy ties
    y = np.round(x + rng.normal(0, 2, n), 0)
    weights = _draws(n, 200, 1)
    result = weighted_spearman(x, y, weights)
    assert result.n_degenerate == 0
    for row, value in zip(weights, result.values, strict=True):
        ex, ey = _expanded(row, x, y)
        assert abs(value - stats.spearmanr(ex, ey).statistic) <= 1e-12


def test_pearson_equals_corrcoef_of_the_expanded_resample() -> None:
    rng = np.random.default_rng(2)
    n = 50
    x = rng.normal(10.0, 3.0, n)  # far from 0: the two-pass centring matters
    y = 0.5 * x + rng.normal(0, 1, n)
    weights = _draws(n, 200, 3)
    result = weighted_pearson(x, y, weights)
    for row, value in zip(weights, result.values, strict=True):
        ex, ey = _expanded(row, x, y)
        assert abs(value - np.corrcoef(ex, ey)[0, 1]) <= 1e-12
        assert abs(value - stats.pearsonr(ex, ey).statistic) <= 1e-12


def test_mean_equals_mean_of_the_expanded_resample() -> None:
    x = np.random.default_rng(4).normal(size=30)
    weights = _draws(30, 100, 5)
    result = weighted_mean(x, weights)
    for row, value in zip(weights, result.values, strict=True):
        assert abs(value - np.mean(np.repeat(x, row))) <= 1e-12


@FAST
@given(
    x=st.lists(st.integers(0, 4), min_size=3, max_size=20),
    seed=st.integers(0, 2**32 - 1),
    kind=st.sampled_from(["spearman", "pearson"]),
)
def test_correlation_matches_scipy_or_is_nan(x: list[int], seed: int, kind: str) -> None:
    rng = np.random.default_rng(seed)
    xs = np.array(x, dtype=float)
    ys = rng.integers(0, 3, xs.shape[0]).astype(float)
    weights = rng.integers(0, 3, size=(6, xs.shape[0]))
    function = weighted_spearman if kind == "spearman" else weighted_pearson
    result = function(xs, ys, weights)
    for row, value, degenerate in zip(weights, result.values, result.degenerate, strict=True):
        ex, ey = _expanded(row, xs, ys)
        constant = ex.size == 0 or np.ptp(ex) == 0 or np.ptp(ey) == 0
        assert degenerate == constant
        if constant:
            assert np.isnan(value)
        elif kind == "spearman":
            assert abs(value - stats.spearmanr(ex, ey).statistic) <= 1e-12
        else:
            assert abs(value - np.corrcoef(ex, ey)[0, 1]) <= 1e-12
    assert result.n_degenerate == int(np.count_nonzero(result.degenerate))


def test_degenerate_draws_are_nan_and_counted() -> None:
    x = np.array([1.0, 2.0, 3.0, 4.0])
    y = np.array([1.0, 1.0, 2.0, 3.0])
    weights = np.array(
        [
            [1, 1, 1, 1],  # fine
            [2, 2, 0, 0],  # y constant (one distinct value carries weight)
            [0, 0, 0, 4],  # one unit: both constant
            [0, 0, 0, 0],  # no weight at all
        ]
    )
    for function in (weighted_spearman, weighted_pearson):
        result = function(x, y, weights)
        assert np.isfinite(result.values[0])
        assert np.all(np.isnan(result.values[1:]))
        np.testing.assert_array_equal(result.degenerate, [False, True, True, True])
        assert result.n_degenerate == 3
    assert np.isnan(weighted_mean(x, weights).values[3])
    assert weighted_mean(x, weights).n_degenerate == 1


def test_all_ties_and_constant_outcome_give_nan_not_errors() -> None:
    weights = _draws(5, 10, 0)
    constant = np.full(5, 0.3)
    varying = np.arange(5.0)
    for function in (weighted_spearman, weighted_pearson):
        assert np.all(np.isnan(function(constant, varying, weights).values))
        assert np.all(np.isnan(function(varying, constant, weights).values))
        assert function(constant, constant, weights).n_degenerate == 10


def test_hand_computed_spearman() -> None:
    # expanded x = [3, 3, 1], y = [1, 1, 2]: ranks (2.5, 2.5, 1) vs (1.5, 1.5, 3): rho = -1
    result = weighted_spearman([3.0, 1.0, 3.0], [1.0, 2.0, 5.0], [2, 1, 0])
    assert result.values[0] == pytest.approx(-1.0, abs=1e-15)


def test_difference_statistic_is_the_difference_of_correlations() -> None:
    rng = np.random.default_rng(7)
    n = 40
    y = rng.integers(0, 5, n).astype(float)
    a = y + rng.normal(0, 1, n)
    b = rng.normal(0, 1, n)
    weights = _draws(n, 50, 8)
    for kind in ("spearman", "pearson"):
        difference = correlation_difference_statistic(a, b, y, kind=kind)(weights)
        first = correlation_statistic(a, y, kind=kind)(weights)
        second = correlation_statistic(b, y, kind=kind)(weights)
        np.testing.assert_allclose(difference, first - second, rtol=0, atol=1e-14)


def test_statistics_accept_any_weight_layout_and_dtype() -> None:
    rng = np.random.default_rng(9)
    x, y = rng.normal(size=12), rng.normal(size=12)
    weights = _draws(12, 7, 10)
    statistic = correlation_statistic(x, y)
    reference = statistic(weights)
    np.testing.assert_array_equal(statistic(np.asfortranarray(weights)), reference)
    np.testing.assert_array_equal(statistic(np.asfortranarray(weights, dtype=float)), reference)
    np.testing.assert_array_equal(statistic(weights.astype(float)), reference)
    np.testing.assert_array_equal(statistic(weights.tolist()), reference)


def test_paired_difference_and_mean_statistics() -> None:
    a = np.array([1.0, 2.0, 4.0])
    b = np.array([0.0, 1.0, 1.0])
    weights = np.array([[1, 1, 1], [3, 0, 0], [0, 1, 2]])
    np.testing.assert_allclose(paired_difference_statistic(a, b)(weights), [5 / 3, 1.0, 7 / 3])
    np.testing.assert_allclose(mean_statistic(a)(weights), [7 / 3, 1.0, 10 / 3])
    assert mean_statistic(a).n_units == 3


def test_real_valued_weights() -> None:
    rng = np.random.default_rng(11)
    x, y = rng.normal(size=10), rng.normal(size=10)
    integer = rng.integers(1, 4, size=(3, 10))
    # scaling all weights by a constant does not change a correlation
    np.testing.assert_allclose(
        weighted_pearson(x, y, integer * 0.25).values,
        weighted_pearson(x, y, integer).values,
        rtol=0,
        atol=1e-13,
    )


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: weighted_spearman([1.0, 2.0], [1.0], [[1, 1]]), "y must have length 2, got 1"),
        (lambda: weighted_pearson([1.0], [1.0], [[1]]), "x must have at least 2 values"),
        (
            lambda: weighted_spearman([1.0, 2.0], [1.0, 2.0], [[1, -1]]),
            "weights must be non-negative",
        ),
        (lambda: weighted_mean([1.0, 2.0], [[1, 1, 1]]), "weights must have 2 columns"),
        (lambda: correlation_statistic([1, 2], [1, 2], kind="kendall"), "kind must be one of"),
        (
            lambda: correlation_difference_statistic([1, 2, 3], [1, 2], [1, 2, 3]),
            "b must have length 3",
        ),
        (lambda: correlation_difference_statistic([1, 2], [1, 2], [1]), "y must have at least 2"),
        (lambda: paired_difference_statistic([1.0, 2.0], [1.0]), "b must have length 2, got 1"),
        (lambda: mean_statistic([np.inf, 1.0]), "values must contain only finite values"),
        (
            lambda: correlation_statistic([1.0, 2.0], [1.0, 2.0])(np.ones((2, 3))),
            r"weights must have shape \(b, 2\)",
        ),
    ],
)
def test_weighted_errors(call: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        call()  # type: ignore[operator]
