"""Pearson (and Spearman) correlations at extreme magnitudes, against scipy.

A correlation does not depend on the scale of its variables, so x * 1e-188
(whose squares underflow to 0) and x * 1e200 (whose squares overflow) must
give scipy's r on the unscaled x; a constant vector stays undefined (NaN)
at any magnitude, it never becomes +-1 or 0.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from gate_service.stats import (
    correlation_difference_statistic,
    correlation_statistic,
    weighted_pearson,
    weighted_spearman,
)

SCALES = (1e-188, 1e-300, 1e200, 1e300, 1.0)


def _data(n: int = 25, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.normal(0, 1, n)
    return x, 0.6 * x + rng.normal(0, 1, n)


def _weights(n: int, b: int = 40, seed: int = 1) -> np.ndarray:
    return np.random.default_rng(seed).multinomial(n, np.full(n, 1 / n), size=b)


def _expanded_pearson(x: np.ndarray, y: np.ndarray, weights: np.ndarray) -> np.ndarray:
    return np.array([stats.pearsonr(np.repeat(x, w), np.repeat(y, w)).statistic for w in weights])


@pytest.mark.parametrize("scale", SCALES)
def test_point_pearson_is_scale_free(scale: float) -> None:
    x, y = _data()
    expected = stats.pearsonr(x, y).statistic
    statistic = correlation_statistic(x * scale, y * scale, kind="pearson")
    assert statistic(np.ones((1, x.shape[0])))[0] == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize(("x_scale", "y_scale"), [(1e-188, 1e200), (1e300, 1e-300)])
def test_point_pearson_with_variables_at_opposite_extremes(x_scale: float, y_scale: float) -> None:
    x, y = _data(seed=2)
    statistic = correlation_statistic(x * x_scale, y * y_scale, kind="pearson")
    assert statistic(np.ones((1, x.shape[0])))[0] == pytest.approx(
        stats.pearsonr(x, y).statistic, abs=1e-12
    )


@pytest.mark.parametrize("scale", SCALES)
def test_weighted_pearson_equals_the_expanded_resample_at_any_scale(scale: float) -> None:
    x, y = _data(seed=3)
    weights = _weights(x.shape[0])
    ours = weighted_pearson(x * scale, y * scale, weights)
    assert ours.n_degenerate == 0
    np.testing.assert_allclose(ours.values, _expanded_pearson(x, y, weights), rtol=0, atol=1e-12)


@pytest.mark.parametrize("scale", [1e-188, 1e200])
def test_far_from_zero_mean_and_extreme_scale(scale: float) -> None:
    # an offset far larger than the spread, then an extreme scale: the
    # offset's ten leading digits cancel exactly in the centring
    x, y = _data(seed=4)
    x = np.round(x * 1024) / 1024 + 1e6
    y = np.round(y * 1024) / 1024 - 3e6
    weights = _weights(x.shape[0])
    ours = weighted_pearson(x * scale, y * scale, weights)
    np.testing.assert_allclose(ours.values, _expanded_pearson(x, y, weights), rtol=0, atol=1e-9)


@pytest.mark.parametrize("scale", [1e-188, 1e200])
def test_difference_statistic_at_extreme_scales(scale: float) -> None:
    x, y = _data(seed=5)
    baseline = np.random.default_rng(6).normal(0, 1, x.shape[0]) + 0.2 * y
    weights = _weights(x.shape[0])
    statistic = correlation_difference_statistic(
        x * scale, baseline * scale, y * scale, kind="pearson"
    )
    expected = _expanded_pearson(x, y, weights) - _expanded_pearson(baseline, y, weights)
    np.testing.assert_allclose(statistic(weights), expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("value", [1e-188, 1e-320, 1e200, 1e300, 0.0, -7.0])
def test_a_constant_vector_is_undefined_at_any_magnitude(value: float) -> None:
    _, y = _data(seed=7)
    constant = np.full(y.shape[0], value)
    weights = _weights(y.shape[0])
    for first, second in [(constant, y), (y * value if value else y, constant)]:
        result = weighted_pearson(first, second, weights)
        assert np.all(np.isnan(result.values)) and result.n_degenerate == weights.shape[0]


def test_a_draw_constant_over_its_units_is_undefined_at_extreme_scales() -> None:
    x = np.array([1.0, 1.0, 2.0, 3.0, 4.0]) * 1e-188
    y = np.array([0.5, 0.2, 0.9, 0.1, 0.4]) * 1e200
    weights = np.array([[3, 2, 0, 0, 0], [1, 1, 1, 1, 1]])
    result = weighted_pearson(x, y, weights)
    assert np.isnan(result.values[0])
    assert result.values[1] == pytest.approx(stats.pearsonr(x / 1e-188, y / 1e200).statistic)


@pytest.mark.parametrize("scale", [1e-188, 1e-300, 1e200, 1e300])
def test_spearman_is_scale_free(scale: float) -> None:
    # ranks never see the magnitudes: this guards that it stays so
    x, y = _data(seed=8)
    weights = _weights(x.shape[0])
    expected = [stats.spearmanr(np.repeat(x, w), np.repeat(y, w)).statistic for w in weights]
    ours = weighted_spearman(x * scale, y * scale, weights)
    np.testing.assert_allclose(ours.values, expected, rtol=0, atol=1e-12)


def test_a_draw_spread_far_below_the_range_is_recomputed_on_its_own_scale() -> None:
    # after the shift by the median (1.0) the three smallest x round to the
    # same value; a draw holding only them is rescaled on its own units
    x = np.array([1e-200, 2e-200, 4e-200, 1.0, 1.5, 2.0, 3.0])
    y = np.array([0.3, 0.1, 0.9, 0.5, 0.2, 0.8, 0.4])
    weights = np.array([[2, 1, 3, 0, 0, 0, 0], [0, 1, 1, 0, 0, 0, 0], [1, 1, 1, 1, 1, 1, 1]])
    result = weighted_pearson(x, y, weights)
    assert result.values[0] == pytest.approx(
        stats.pearsonr(np.repeat(x[:3] * 1e200, [2, 1, 3]), np.repeat(y[:3], [2, 1, 3])).statistic,
        abs=1e-12,
    )
    assert result.values[1] == pytest.approx(1.0, abs=1e-12)
    assert result.values[2] == pytest.approx(stats.pearsonr(x, y).statistic, abs=1e-12)
