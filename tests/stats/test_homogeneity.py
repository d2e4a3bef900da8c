"""Homogeneity tests against chi2_contingency and f_oneway."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from gate_service.stats import homogeneity_test, proportion_homogeneity_test


def test_proportions_equal_chi2_contingency_without_correction() -> None:
    rng = np.random.default_rng(0)
    groups = np.repeat(["t0", "t1", "t2", "t3"], [3, 4, 2, 5])
    trials = rng.integers(10, 30, groups.shape[0])
    proportions = rng.binomial(trials, np.where(groups == "t2", 0.7, 0.4)) / trials
    ours = homogeneity_test(proportions, groups, trials=trials)
    successes = np.array(
        [np.sum((proportions * trials)[groups == g]) for g in ("t0", "t1", "t2", "t3")]
    )
    totals = np.array([np.sum(trials[groups == g]) for g in ("t0", "t1", "t2", "t3")])
    table = np.column_stack([successes, totals - successes])
    statistic, p, df, _ = stats.chi2_contingency(table, correction=False)
    assert ours.method == "chi2"
    assert ours.statistic == pytest.approx(statistic, abs=1e-10)
    assert ours.p == pytest.approx(p, abs=1e-12)
    assert ours.df == df == 3 and ours.df_denominator is None and ours.n_groups == 4


def test_hand_computed_two_groups() -> None:
    # 2/10 vs 8/10: the table [[2, 8], [8, 2]] has chi2 = (2*2 - 8*8)^2 * 20 / 10^4 = 7.2
    result = proportion_homogeneity_test([0.2, 0.8], [0, 1], 10)
    assert result.statistic == pytest.approx(7.2, abs=1e-12)
    assert result.p == pytest.approx(stats.chi2.sf(7.2, 1), abs=1e-15)


def test_all_failures_are_homogeneous() -> None:
    result = proportion_homogeneity_test([0.0, 0.0, 0.0], [0, 1, 2], 20)
    assert (result.statistic, result.p, result.df) == (0.0, 1.0, 2)


def test_reals_use_one_way_anova() -> None:
    rng = np.random.default_rng(1)
    groups = np.repeat([0, 1, 2], 6)
    values = rng.normal(0, 1, 18) + groups * 0.5
    ours = homogeneity_test(values, groups)
    theirs = stats.f_oneway(*(values[groups == g] for g in range(3)))
    assert ours.method == "anova"
    assert ours.statistic == pytest.approx(theirs.statistic, abs=1e-12)
    assert ours.p == pytest.approx(theirs.pvalue, abs=1e-12)
    assert (ours.df, ours.df_denominator) == (2, 15)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda: proportion_homogeneity_test([0.1, 0.2], [0, 0], 5),
            "groups must have at least 2 distinct labels, got 1",
        ),
        (
            lambda: proportion_homogeneity_test([0.1, -0.2], [0, 1], 5),
            r"proportions must lie in \[0, 1\]",
        ),
        (
            lambda: proportion_homogeneity_test([0.1, 0.2], [0, 1], [5, -1]),
            "trials must be positive",
        ),
        (lambda: homogeneity_test([1.0, 2.0], [0, 1]), "values must have more entries than groups"),
    ],
)
def test_homogeneity_errors(call: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        call()  # type: ignore[operator]
