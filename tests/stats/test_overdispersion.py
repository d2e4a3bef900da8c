"""Overdispersion chi-square: a hand-computed example and scipy's chi-square."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from gate_service.stats import overdispersion_test


def _chi2_sf_3_df(x: float) -> float:
    """Closed form of the chi-square survival function with 3 df."""
    return 2.0 * (1.0 - 0.5 * (1.0 + math.erf(math.sqrt(x) / math.sqrt(2.0)))) + math.sqrt(
        2.0 * x / math.pi
    ) * math.exp(-x / 2.0)


def test_hand_computed_example() -> None:
    # group a: p = .2, .4, .6 with m = 10: mean .4, binomial variance .024,
    #   squared deviations .08 -> chi2 = 10/3 on 2 df
    # group b: p = .5, .5 -> chi2 0 on 1 df
    # group c: p = 0, 0 -> pooled proportion 0: excluded, df 0
    result = overdispersion_test(
        [0.2, 0.4, 0.6, 0.5, 0.5, 0.0, 0.0], ["a", "a", "a", "b", "b", "c", "c"], 10
    )
    assert result.chi2 == pytest.approx(10 / 3, abs=1e-12)
    assert result.df == 3
    assert result.ratio == pytest.approx(10 / 9, abs=1e-12)
    assert result.p == pytest.approx(_chi2_sf_3_df(10 / 3), abs=1e-12)
    assert result.p == pytest.approx(stats.chi2.sf(10 / 3, 3), abs=1e-15)
    assert result.n_groups == 3 and result.n_excluded == 1
    a, b, c = result.per_group
    assert (a.group, a.k, a.df) == ("a", 3, 2)
    assert a.mean == pytest.approx(0.4) and a.chi2 == pytest.approx(10 / 3)
    assert a.ratio == pytest.approx(5 / 3)
    assert (b.chi2, b.df, b.excluded) == (0.0, 1, False)
    assert (c.chi2, c.df, c.excluded) == (0.0, 0, True)
    assert np.isnan(c.ratio)


def test_unequal_trials_use_the_pooled_mean() -> None:
    # p = .2 of 10 and .5 of 40: pooled mean 22/50 = .44,
    # chi2 = (10 * .24^2 + 40 * .06^2) / (.44 * .56) = .72 / .2464
    result = overdispersion_test([0.2, 0.5], [1, 1], [10, 40])
    assert result.chi2 == pytest.approx(0.72 / 0.2464, abs=1e-12)
    assert result.per_group[0].mean == pytest.approx(0.44)
    table = np.array([[2, 8], [20, 20]])  # the group's 2 x 2 table of successes, failures
    assert result.chi2 == pytest.approx(
        stats.chi2_contingency(table, correction=False)[0], abs=1e-12
    )
    assert result.p == pytest.approx(stats.chi2.sf(result.chi2, 1), abs=1e-15)


def test_binomial_noise_gives_a_ratio_near_one() -> None:
    rng = np.random.default_rng(0)
    groups = np.repeat(np.arange(30), 20)
    proportions = rng.binomial(50, 0.3, groups.shape[0]) / 50
    result = overdispersion_test(proportions, groups, 50)
    assert result.df == 30 * 19
    assert 0.85 < result.ratio < 1.15


def test_no_degrees_of_freedom() -> None:
    result = overdispersion_test([1.0, 1.0, 0.3], [0, 0, 1], 5)
    assert result.df == 0 and result.chi2 == 0.0
    assert np.isnan(result.ratio) and np.isnan(result.p)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (([0.1, 1.2], [0, 0], 5), r"proportions must lie in \[0, 1\]"),
        (([0.1, 0.2], [0], 5), "groups must have length 2, got 1"),
        (([0.1, 0.2], [0, 0], 0), "trials must be positive"),
        (([0.1, 0.2], [0, 0], [5, 5, 5]), "trials must have length 2, got 3"),
        (([0.1, 0.2], [0, 0], "many"), "trials must be a positive number or an array of them"),
        (([0.1, 0.2], [0.5, 1.5], 5), "groups must hold integer or string labels"),
        (([], [], 5), "proportions must not be empty"),
    ],
)
def test_overdispersion_errors(arguments: tuple[object, ...], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        overdispersion_test(*arguments)  # type: ignore[arg-type]
