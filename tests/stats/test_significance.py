"""Sign-flip and paired t tests against scipy and hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from gate_service.stats import paired_t_test, sign_flip_test


def _mean(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(x, axis=axis)


@pytest.mark.parametrize(
    ("differences", "alternative", "p"),
    [
        ([1.0, 2.0, 3.0], "two-sided", 2 / 8),  # only all-plus and all-minus reach |T| = 6
        ([1.0, -2.0, 4.0], "two-sided", 6 / 8),  # sums +-7, +-5, +-3, +-1; |T| >= 3
        ([1.0, -2.0, 4.0], "greater", 3 / 8),  # T in {7, 5, 3}
        ([1.0, -2.0, 4.0], "less", 6 / 8),  # T in {3, 1, -1, -3, -5, -7}
        ([0.0, 2.0, 3.0], "two-sided", 4 / 8),  # the zero's flip changes nothing
        ([0.0, 0.0], "two-sided", 1.0),
    ],
)
def test_sign_flip_hand_computed(differences: list[float], alternative: str, p: float) -> None:
    result = sign_flip_test(differences, alternative=alternative)
    assert result.p == pytest.approx(p, abs=1e-15)
    assert result.exact
    assert result.n_patterns == 2 ** len(differences)
    assert result.statistic == pytest.approx(np.mean(differences))


def test_min_attainable_p() -> None:
    assert sign_flip_test([1.0, 2.0, 3.0]).min_attainable_p == pytest.approx(2 / 8)
    assert sign_flip_test([1.0, 2.0, 3.0], alternative="greater").min_attainable_p == pytest.approx(
        1 / 8
    )
    with_zero = sign_flip_test([0.0, 2.0, 3.0])
    assert with_zero.n_zero == 1
    assert with_zero.min_attainable_p == pytest.approx(2 / 4)
    assert sign_flip_test([0.0, 0.0]).min_attainable_p == 1.0
    assert sign_flip_test(np.arange(1.0, 21.0)).min_attainable_p == pytest.approx(2 / 2**20)
    monte_carlo = sign_flip_test(
        np.arange(1.0, 31.0), rng=np.random.default_rng(0), n_resamples=999
    )
    assert not monte_carlo.exact
    assert monte_carlo.min_attainable_p == pytest.approx(1 / 1000)
    assert monte_carlo.p == pytest.approx(1 / 1000)  # nothing beats all-positive


@pytest.mark.parametrize("alternative", ["two-sided", "greater", "less"])
@pytest.mark.parametrize("seed", range(4))
def test_sign_flip_equals_scipy_exact_permutation_test(alternative: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 4 + 2 * seed
    for d in (rng.normal(0.3, 1.0, n), rng.integers(-3, 4, n).astype(float)):
        ours = sign_flip_test(d, alternative=alternative)
        theirs = stats.permutation_test(
            (d,),
            _mean,
            permutation_type="samples",
            n_resamples=np.inf,
            alternative=alternative,
            vectorized=True,
        )
        assert ours.p == pytest.approx(theirs.pvalue, abs=1e-15)


def test_exact_enumeration_at_n_20() -> None:
    d = np.random.default_rng(1).normal(0.2, 1.0, 20)
    result = sign_flip_test(d)
    assert result.exact and result.n_patterns == 2**20
    # against a direct enumeration of the 2^20 patterns
    count = 0
    for start in range(0, 2**20, 2**16):
        patterns = np.arange(start, start + 2**16)[:, np.newaxis]
        signs = 1 - 2 * ((patterns >> np.arange(20)) & 1).astype(np.int8)
        count += int(np.sum(np.abs(signs @ d) >= abs(d.sum()) - 1e-9))
    expected = count / 2**20
    assert result.p == pytest.approx(expected, abs=1e-15)


def test_monte_carlo_agrees_with_exact_and_is_seeded() -> None:
    d = np.random.default_rng(2).normal(0.15, 1.0, 22)
    exact = sign_flip_test(d, max_exact_n=22)
    first = sign_flip_test(d, rng=np.random.default_rng(3), n_resamples=20_000)
    again = sign_flip_test(d, rng=np.random.default_rng(3), n_resamples=20_000)
    assert exact.exact and not first.exact
    assert first.p == again.p
    tolerance = 4 * np.sqrt(exact.p * (1 - exact.p) / 20_000) + 1 / 20_001
    assert abs(first.p - exact.p) < tolerance


def test_paired_t_equals_scipy() -> None:
    rng = np.random.default_rng(4)
    a = rng.normal(1.0, 1.0, 15)
    b = a - rng.normal(0.4, 0.8, 15)
    for alternative in ("two-sided", "greater", "less"):
        ours = paired_t_test(a - b, alternative=alternative)
        one_sample = stats.ttest_1samp(a - b, 0.0, alternative=alternative)
        related = stats.ttest_rel(a, b, alternative=alternative)
        assert ours.statistic == pytest.approx(one_sample.statistic, abs=1e-12)
        assert ours.p == pytest.approx(one_sample.pvalue, abs=1e-12)
        assert ours.p == pytest.approx(related.pvalue, abs=1e-12)
        assert ours.df == 14
    shifted = paired_t_test(a - b, null=0.5)
    assert shifted.statistic == pytest.approx(stats.ttest_1samp(a - b, 0.5).statistic, abs=1e-12)


def test_paired_t_hand_computed_and_zero_variance() -> None:
    # d = [1, 2, 3]: mean 2, sd 1, se 1/sqrt(3): t = 2 sqrt(3)
    result = paired_t_test([1.0, 2.0, 3.0])
    assert result.statistic == pytest.approx(2 * np.sqrt(3), abs=1e-12)
    assert result.standard_error == pytest.approx(1 / np.sqrt(3), abs=1e-15)
    constant = paired_t_test([2.0, 2.0, 2.0])
    assert constant.statistic == np.inf and constant.p == 0.0
    zero = paired_t_test([0.0, 0.0])
    assert np.isnan(zero.statistic) and np.isnan(zero.p)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: sign_flip_test([]), "differences must not be empty"),
        (lambda: sign_flip_test([1.0, np.nan]), "differences must contain only finite values"),
        (lambda: sign_flip_test([1.0], alternative="bigger"), "alternative must be one of"),
        (
            lambda: sign_flip_test(np.ones(21)),
            r"rng is required for the Monte Carlo sign-flip test \(n = 21 > max_exact_n\)",
        ),
        (
            lambda: sign_flip_test(np.ones(21), rng=np.random.default_rng(0), n_resamples=0),
            "n_resamples must be at least 1",
        ),
        (lambda: sign_flip_test(np.ones(21), rng=0), "rng must be a numpy.random.Generator"),  # type: ignore[arg-type]
        (lambda: sign_flip_test([1.0], max_exact_n=25), "max_exact_n must be at most 24"),
        (lambda: sign_flip_test([1.0], max_exact_n=0), "max_exact_n must be at least 1"),
        (lambda: paired_t_test([1.0]), "differences must have at least 2 values"),
        (lambda: paired_t_test([1.0, 2.0], alternative="up"), "alternative must be one of"),
        (lambda: paired_t_test([1.0, 2.0], null=np.inf), "null must be a finite real number"),
    ],
)
def test_significance_errors(call: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        call()  # type: ignore[operator]
