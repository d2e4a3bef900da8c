"""Percentile, BCa and t intervals: hand-computed cases, the textbook formula, scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats
from scipy.stats import norm
from statsmodels.stats.weightstats import DescrStatsW

from gate_service.stats import (
    acceleration,
    bca_interval,
    mean_t_interval,
    percentile_interval,
    t_interval,
)


def test_percentile_interval_hand_computed() -> None:
    # linear quantiles of 1..10 at 0.1 and 0.9: positions 0.9 and 8.1
    interval = percentile_interval(np.arange(1.0, 11.0), level=0.8)
    assert interval.low == pytest.approx(1.9, abs=1e-12)
    assert interval.high == pytest.approx(9.1, abs=1e-12)
    assert interval.method == "percentile"
    assert interval.n_used == 10
    assert interval.bias_correction is None


def test_percentile_interval_ignores_nan_draws() -> None:
    with_nan = np.array([np.nan, 1.0, 2.0, np.nan, 3.0])
    interval = percentile_interval(with_nan, level=0.5)
    assert (interval.low, interval.high) == (1.5, 2.5)
    assert interval.n_used == 3
    empty = percentile_interval(np.array([np.nan]))
    assert np.isnan(empty.low) and np.isnan(empty.high) and empty.n_used == 0


def _textbook_bca(
    distribution: np.ndarray, estimate: float, jackknife: np.ndarray, level: float
) -> tuple[float, float]:
    """Efron & Tibshirani (1993) 14.3, written out term by term."""
    b = len(distribution)
    below = sum(1.0 for value in distribution if value < estimate)
    equal = sum(1.0 for value in distribution if value == estimate)
    z0 = norm.ppf((below + 0.5 * equal) / b)
    mean = sum(jackknife) / len(jackknife)
    numerator = sum((mean - value) ** 3 for value in jackknife)
    denominator = 6.0 * sum((mean - value) ** 2 for value in jackknife) ** 1.5
    a = numerator / denominator
    bounds = []
    for z_alpha in (norm.ppf((1 - level) / 2), norm.ppf((1 + level) / 2)):
        bounds.append(norm.cdf(z0 + (z0 + z_alpha) / (1 - a * (z0 + z_alpha))))
    ordered = sorted(distribution)
    result = []
    for q in bounds:  # linear interpolation between order statistics
        position = q * (b - 1)
        low = int(np.floor(position))
        high = min(low + 1, b - 1)
        result.append(ordered[low] + (position - low) * (ordered[high] - ordered[low]))
    return result[0], result[1]


def test_bca_matches_the_textbook_formula_on_a_tiny_case() -> None:
    data = np.array([1.0, 2.0, 4.0, 7.0, 11.0])
    rng = np.random.default_rng(0)
    distribution = np.array([data[rng.integers(0, 5, 5)].mean() for _ in range(200)])
    jackknife = np.array([np.delete(data, i).mean() for i in range(5)])
    interval = bca_interval(distribution, data.mean(), jackknife, level=0.9)
    low, high = _textbook_bca(distribution, data.mean(), jackknife, 0.9)
    assert interval.low == pytest.approx(low, abs=1e-12)
    assert interval.high == pytest.approx(high, abs=1e-12)
    assert interval.acceleration == pytest.approx(acceleration(jackknife), abs=0)
    assert interval.method == "bca"


def test_acceleration_hand_computed() -> None:
    # d = mean - values = [1, 1, -2]: sum d^3 = -6, sum d^2 = 6 -> a = -6 / (6 * 6^1.5)
    assert acceleration([1.0, 1.0, 4.0]) == pytest.approx(-1.0 / 6.0**1.5, abs=1e-15)
    assert acceleration([2.0, 2.0, 2.0]) == 0.0  # constant jackknife: a = 0
    assert acceleration([np.nan, 1.0, 1.0, 4.0]) == acceleration([1.0, 1.0, 4.0])


def test_bca_without_acceleration_is_the_bias_corrected_percentile() -> None:
    distribution = np.linspace(0.0, 1.0, 101)
    interval = bca_interval(distribution, 0.5, [1.0, 1.0], level=0.9)
    assert interval.acceleration == 0.0
    # estimate at the median: z0 = 0 and the interval is the percentile one
    assert interval.bias_correction == pytest.approx(0.0, abs=1e-12)
    reference = percentile_interval(distribution, level=0.9)
    assert interval.low == pytest.approx(reference.low, abs=1e-12)
    assert interval.high == pytest.approx(reference.high, abs=1e-12)


def test_bca_is_undefined_when_the_estimate_is_outside_the_distribution() -> None:
    interval = bca_interval([1.0, 2.0, 3.0], 10.0, [1.0, 2.0, 4.0])
    assert np.isnan(interval.low) and np.isnan(interval.high)
    assert interval.bias_correction == np.inf


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda: percentile_interval([1.0, 2.0], level=1.0),
            "level must be strictly between 0 and 1",
        ),
        (lambda: percentile_interval([1.0, 2.0], level="high"), "level must be a number"),  # type: ignore[arg-type]
        (lambda: percentile_interval([[1.0, 2.0]]), "distribution must be one-dimensional"),
        (lambda: percentile_interval(["a"]), "distribution must be an array of real numbers"),
        (lambda: bca_interval([1.0], "x", [1.0]), "estimate must be a real number"),  # type: ignore[arg-type]
        (lambda: bca_interval([1.0], 1.0, [[1.0]]), "jackknife_values must be one-dimensional"),
        (
            lambda: bca_interval([1.0], 1.0, [1.0], level=0),
            "level must be strictly between 0 and 1",
        ),
        (lambda: acceleration([[1.0]]), "jackknife_values must be one-dimensional"),
        (lambda: t_interval(0.0, -1.0, 3), "standard_error must be at least 0"),
        (lambda: t_interval(0.0, 1.0, 0), "df must be positive"),
        (lambda: t_interval(float("nan"), 1.0, 3), "estimate must be a finite real number"),
        (lambda: t_interval(0.0, 1.0, 3, level=1.0), "level must be strictly between 0 and 1"),
        (lambda: mean_t_interval([1.0]), "values must have at least 2 values"),
        (lambda: mean_t_interval([1.0, float("inf")]), "values must contain only finite values"),
    ],
)
def test_interval_errors(call: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        call()  # type: ignore[operator]


def test_t_interval_hand_computed() -> None:
    # t_(4, 0.975) = 2.7764451051977987
    interval = t_interval(1.0, 0.5, 4)
    assert interval.low == pytest.approx(1.0 - 0.5 * 2.7764451051977987, rel=1e-14)
    assert interval.high == pytest.approx(1.0 + 0.5 * 2.7764451051977987, rel=1e-14)
    assert (interval.method, interval.df, interval.standard_error) == ("t", 4.0, 0.5)
    assert (interval.estimate, interval.level, interval.n_used) == (1.0, 0.95, 0)
    point = t_interval(2.0, 0.0, 7, level=0.9)
    assert (point.low, point.high) == (2.0, 2.0)


@pytest.mark.parametrize("level", [0.8, 0.95, 0.99])
@pytest.mark.parametrize("df", [1, 2.5, 6, 28, 1000])
def test_t_interval_matches_scipy(df: float, level: float) -> None:
    interval = t_interval(-0.3, 0.07, df, level=level)
    low, high = stats.t.interval(level, df, loc=-0.3, scale=0.07)
    assert interval.low == pytest.approx(low, rel=1e-12)
    assert interval.high == pytest.approx(high, rel=1e-12)


@pytest.mark.parametrize("n", [2, 5, 10, 49])
def test_mean_t_interval_matches_scipy_and_statsmodels(n: int) -> None:
    values = np.random.default_rng(n).gamma(2.0, size=n)
    interval = mean_t_interval(values, level=0.95)
    low, high = stats.t.interval(0.95, n - 1, loc=values.mean(), scale=stats.sem(values))
    assert (interval.low, interval.high) == pytest.approx((low, high), rel=1e-12)
    assert interval.low == pytest.approx(DescrStatsW(values).tconfint_mean(0.05)[0], rel=1e-12)
    assert interval.high == pytest.approx(DescrStatsW(values).tconfint_mean(0.05)[1], rel=1e-12)
    assert (interval.df, interval.n_used) == (n - 1, n)
    assert interval.standard_error == pytest.approx(stats.sem(values), rel=1e-12)


def test_mean_t_interval_hand_computed() -> None:
    # 1, 2, 3, 4, 5: mean 3, sd sqrt(2.5), se sqrt(0.5)
    interval = mean_t_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    half = 2.7764451051977987 * np.sqrt(0.5)
    assert (interval.low, interval.high) == pytest.approx((3.0 - half, 3.0 + half), rel=1e-14)
