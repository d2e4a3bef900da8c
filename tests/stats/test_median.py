"""`stats.median_test` and `median_power` against statsmodels, scipy and hand counts."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats
from statsmodels.stats.descriptivestats import sign_test

from gate_service.stats import median_power, median_test

#: sorted: -1.1 -0.3 0.1 0.4 0.8 0.9 1.2 1.7 2.5 3.0
TEN = np.array([1.2, -0.3, 0.8, 2.5, 0.1, -1.1, 0.9, 1.7, 0.4, 3.0])


def test_ten_differences_by_hand() -> None:
    """k = 2: 2 P(B_10 <= 1) = 22/1024 <= 0.05 < 2 P(B_10 <= 2) = 112/1024; the interval
    is d_(2) to d_(9), its coverage 1 - 22/1024; p = 2 P(B_10 >= 8) = 112/1024."""
    result = median_test(TEN)
    assert result.k == 2
    assert result.ci == (-0.3, 2.5)
    assert result.coverage == pytest.approx(1 - 22 / 1024, abs=1e-15)
    assert result.p == pytest.approx(112 / 1024, abs=1e-15)
    assert result.median == pytest.approx(0.85)
    assert (result.positive, result.nonzero) == (8, 10)


@pytest.mark.parametrize("seed", range(6))
def test_the_p_is_statsmodels_sign_test_and_scipys_binomtest(seed: int) -> None:
    rng = np.random.default_rng(seed)
    d = np.round(rng.normal(0.3, 1.0, size=int(rng.integers(6, 40))), 1)  # some zeros
    result = median_test(d)
    _, p = sign_test(d, 0.0)
    assert result.p == pytest.approx(p, abs=1e-12)
    nonzero = d[d != 0]
    expected = stats.binomtest(int((nonzero > 0).sum()), nonzero.size, 0.5).pvalue
    assert result.p == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("n", [6, 9, 15, 30])
def test_the_interval_has_the_stated_coverage_on_a_skewed_law(n: int) -> None:
    """Lognormal(0, 1) - 1 has median 0: the interval covers it with probability equal to
    its exact coverage (Monte Carlo, 20,000 samples), skew or not."""
    rng = np.random.default_rng(n)
    samples = np.exp(rng.normal(size=(20_000, n))) - 1.0
    result = median_test(samples[0])
    assert result.k is not None and result.coverage is not None
    ordered = np.sort(samples, axis=1)
    covered = (ordered[:, result.k - 1] <= 0.0) & (ordered[:, n - result.k] >= 0.0)
    assert covered.mean() == pytest.approx(result.coverage, abs=4 * np.sqrt(0.05 * 0.95 / 20_000))


def test_too_few_differences_have_no_interval() -> None:
    result = median_test(np.array([1.0, 2.0, 3.0, 4.0, 5.0]))  # 2^(1-5) = 0.0625 > 0.05
    assert result.ci is None and result.k is None and result.coverage is None
    assert result.smallest_p == pytest.approx(0.0625)


@pytest.mark.parametrize("n", [10, 20, 40])
def test_the_median_power_is_80_percent_by_simulation(n: int) -> None:
    """At the shift median_power returns, normal samples pass (interval above 0 and
    two-sided p < 0.05) 80% of the time."""
    delta = median_power(n, 1.0)
    assert delta is not None
    rng = np.random.default_rng(n)
    passes = 0
    trials = 2000
    for _ in range(trials):
        result = median_test(rng.normal(delta, 1.0, size=n))
        passes += bool(result.ci is not None and result.ci[0] > 0.0 and result.p < 0.05)
    assert passes / trials == pytest.approx(0.8, abs=4 * np.sqrt(0.16 / trials))


def test_median_power_scales_with_the_sd_and_has_no_answer_below_six() -> None:
    assert median_power(20, 2.0) == pytest.approx(2.0 * median_power(20, 1.0))
    assert median_power(5, 1.0) is None
