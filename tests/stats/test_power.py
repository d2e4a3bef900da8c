"""Minimum detectable effects: exact hand-computed values."""

from __future__ import annotations

import math

import pytest
from scipy import stats

from gate_service.stats import minimum_detectable_correlation, minimum_detectable_mean_difference
from gate_service.stats.power import (
    minimum_detectable_effect,
    minimum_detectable_variance_ratio,
)

Z_975 = 1.959963984540054  # standard normal quantiles
Z_80 = 0.8416212335729143


def test_minimum_detectable_correlation() -> None:
    # n = 28: tanh((1.95996... + 0.84162...) / sqrt(25)) = tanh(0.56031...)
    result = minimum_detectable_correlation(28)
    assert result.effect == pytest.approx(0.5082126283577936, abs=1e-12)
    assert result.effect == pytest.approx(math.tanh((Z_975 + Z_80) / 5.0), abs=1e-14)
    assert (result.n, result.alpha, result.power, result.method) == (28, 0.05, 0.8, "fisher_z")


def test_minimum_detectable_mean_difference() -> None:
    # n = 16, sd = 2: (1.95996... + 0.84162...) * 2 / 4
    result = minimum_detectable_mean_difference(16, 2.0)
    assert result.effect == pytest.approx(1.4007926090564842, abs=1e-12)
    t_based = minimum_detectable_mean_difference(16, 2.0, method="t")
    assert t_based.effect > result.effect  # Student quantiles are wider
    assert t_based.method == "t"


def test_minimum_detectable_effect_from_a_standard_error() -> None:
    # normal: (1.95996... + 0.84162...) * 0.1
    result = minimum_detectable_effect(0.1, 812)
    assert result.effect == pytest.approx((Z_975 + Z_80) * 0.1, abs=1e-14)
    assert (result.method, result.standard_error, result.df, result.n) == ("normal", 0.1, None, 812)
    # Student, 5 df (tables): t_0.975(5) = 2.570582, t_0.8(5) = 0.919544
    t_based = minimum_detectable_effect(0.1, 6, df=5)
    assert t_based.effect == pytest.approx((2.570582 + 0.919544) * 0.1, abs=1e-7)
    assert (t_based.method, t_based.df) == ("t", 5)
    # the mean-difference formula is the special case se = sd / sqrt(n)
    assert minimum_detectable_effect(2.0 / 4.0, 16).effect == pytest.approx(
        minimum_detectable_mean_difference(16, 2.0).effect, abs=1e-14
    )


def test_minimum_detectable_variance_ratio() -> None:
    # df = 10 (tables): chi2_0.95(10) = 18.307038, chi2_0.2(10) = 6.179079
    result = minimum_detectable_variance_ratio(10, 40)
    assert result.effect == pytest.approx(18.307038 / 6.179079, abs=1e-6)
    assert (result.method, result.df) == ("chi2_scaled", 10)
    # power exactly 0.8 under the scaled chi-square model it assumes
    critical = stats.chi2.ppf(0.95, 10)
    assert stats.chi2.sf(critical / result.effect, 10) == pytest.approx(0.8, abs=1e-12)


def test_smaller_alpha_and_more_power_need_larger_effects() -> None:
    base = minimum_detectable_correlation(50).effect
    assert minimum_detectable_correlation(50, alpha=0.01).effect > base
    assert minimum_detectable_correlation(50, power=0.9).effect > base
    assert minimum_detectable_correlation(500).effect < base


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: minimum_detectable_correlation(3), "n must be at least 4, got 3"),
        (lambda: minimum_detectable_correlation(10.5), "n must be an integer"),  # type: ignore[arg-type]
        (
            lambda: minimum_detectable_correlation(10, alpha=0.0),
            "alpha must be strictly between 0 and 1",
        ),
        (
            lambda: minimum_detectable_correlation(10, power=1.2),
            "power must be strictly between 0 and 1",
        ),
        (lambda: minimum_detectable_mean_difference(1, 1.0), "n must be at least 2, got 1"),
        (lambda: minimum_detectable_mean_difference(5, -1.0), "sd must be non-negative"),
        (
            lambda: minimum_detectable_mean_difference(5, 1.0, method="exact"),
            "method must be one of",
        ),
        (lambda: minimum_detectable_effect(0.0, 5), "standard_error must be positive"),
        (lambda: minimum_detectable_effect(float("nan"), 5), "standard_error must be a finite"),
        (lambda: minimum_detectable_effect(0.1, 5, df=0), "df must be at least 1, got 0"),
        (lambda: minimum_detectable_variance_ratio(0, 5), "df must be at least 1, got 0"),
    ],
)
def test_power_errors(call: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        call()  # type: ignore[operator]
