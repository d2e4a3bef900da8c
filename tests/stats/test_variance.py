"""One-way ANOVA against scipy, the two-way decomposition against statsmodels."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import statsmodels.formula.api as smf
from scipy import stats
from statsmodels.stats.anova import anova_lm

from gate_service.stats import one_way_anova, two_way_variance_decomposition


def test_one_way_anova_equals_f_oneway() -> None:
    rng = np.random.default_rng(0)
    groups = np.repeat(["a", "b", "c", "d"], [5, 7, 6, 4])
    values = rng.normal(0, 1, groups.shape[0]) + (groups == "b") * 0.8
    ours = one_way_anova(values, groups)
    theirs = stats.f_oneway(*(values[groups == g] for g in "abcd"))
    assert ours.statistic == pytest.approx(theirs.statistic, abs=1e-12)
    assert ours.p == pytest.approx(theirs.pvalue, abs=1e-12)
    assert (ours.df_between, ours.df_within, ours.n_groups) == (3, 18, 4)


def test_one_way_anova_hand_computed_and_zero_within_variance() -> None:
    # groups [1, 3] and [5, 7]: SS_between = 4 * 2^2 = 16, SS_within = 4, F = 16 / (4 / 2) = 8
    result = one_way_anova([1.0, 3.0, 5.0, 7.0], [0, 0, 1, 1])
    assert (result.ss_between, result.ss_within, result.statistic) == (16.0, 4.0, 8.0)
    separated = one_way_anova([1.0, 1.0, 2.0, 2.0], [0, 0, 1, 1])
    assert separated.statistic == np.inf and separated.p == 0.0
    flat = one_way_anova([1.0, 1.0, 1.0, 1.0], [0, 0, 1, 1])
    assert np.isnan(flat.statistic) and np.isnan(flat.p)


def _grid(n_targets: int, n_sources: int, replicates: np.ndarray, seed: int) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    target_effect = rng.normal(0, 1.0, n_targets)
    source_effect = rng.normal(0, 0.5, n_sources)
    interaction = rng.normal(0, 0.4, (n_targets, n_sources))
    rows = []
    for t in range(n_targets):
        for s in range(n_sources):
            for _ in range(int(replicates[t, s])):
                value = target_effect[t] + source_effect[s] + interaction[t, s] + rng.normal(0, 0.3)
                rows.append({"target": f"t{t}", "source": f"s{s}", "y": value})
    return pd.DataFrame(rows)


def _statsmodels(frame: pd.DataFrame, formula: str) -> pd.DataFrame:
    return anova_lm(smf.ols(formula, data=frame).fit(), typ=1)


def test_complete_grid_one_value_per_cell() -> None:
    frame = _grid(6, 5, np.ones((6, 5)), 1)
    ours = two_way_variance_decomposition(frame.y, frame.target, frame.source)
    table = _statsmodels(frame, "y ~ C(target) + C(source)")
    assert ours.ss_target == pytest.approx(table.loc["C(target)", "sum_sq"], rel=1e-10)
    assert ours.ss_source == pytest.approx(table.loc["C(source)", "sum_sq"], rel=1e-10)
    assert ours.ss_residual == pytest.approx(table.loc["Residual", "sum_sq"], rel=1e-10)
    assert (ours.df_target, ours.df_source, ours.df_residual) == (5, 4, 20)
    assert ours.balanced and ours.complete and not ours.replicated
    assert ours.ss_interaction is None and ours.share_interaction is None
    assert ours.share_target + ours.share_source + ours.share_residual == pytest.approx(
        1.0, abs=1e-12
    )


def test_hand_computed_two_by_two() -> None:
    # y = [[1, 2], [3, 6]]: grand mean 3, target means 1.5 and 4.5 (SS 9),
    # source means 2 and 4 (SS 4), total SS 14, residual 1
    result = two_way_variance_decomposition([1.0, 2.0, 3.0, 6.0], [0, 0, 1, 1], [0, 1, 0, 1])
    assert (result.ss_target, result.ss_source, result.ss_residual, result.ss_total) == (
        pytest.approx(9.0),
        pytest.approx(4.0),
        pytest.approx(1.0),
        pytest.approx(14.0),
    )
    assert result.share_target == pytest.approx(9 / 14)


def test_missing_cells_use_sequential_sums_of_squares() -> None:
    replicates = np.ones((6, 5))
    replicates[0, 0] = replicates[2, 3] = replicates[5, 1] = 0
    frame = _grid(6, 5, replicates, 2)
    ours = two_way_variance_decomposition(frame.y, frame.target, frame.source)
    table = _statsmodels(frame, "y ~ C(target) + C(source)")
    assert not ours.complete and not ours.balanced
    assert ours.n_cells == 27
    assert ours.ss_target == pytest.approx(table.loc["C(target)", "sum_sq"], rel=1e-10)
    assert ours.ss_source == pytest.approx(table.loc["C(source)", "sum_sq"], rel=1e-10)
    assert ours.ss_residual == pytest.approx(table.loc["Residual", "sum_sq"], rel=1e-10)
    assert ours.df_residual == int(table.loc["Residual", "df"])
    assert ours.share_target + ours.share_source + ours.share_residual == pytest.approx(
        1.0, abs=1e-12
    )


@pytest.mark.parametrize("balanced", [True, False])
def test_replicates_separate_interaction_from_residual(balanced: bool) -> None:
    rng = np.random.default_rng(3)
    replicates = np.full((5, 4), 3) if balanced else rng.integers(1, 4, (5, 4))
    replicates[0, 0] = 3
    frame = _grid(5, 4, replicates, 4)
    ours = two_way_variance_decomposition(frame.y, frame.target, frame.source)
    table = _statsmodels(frame, "y ~ C(target) * C(source)")
    assert ours.replicated and ours.balanced == balanced
    assert ours.ss_target == pytest.approx(table.loc["C(target)", "sum_sq"], rel=1e-10)
    assert ours.ss_source == pytest.approx(table.loc["C(source)", "sum_sq"], rel=1e-10)
    assert ours.ss_interaction == pytest.approx(
        table.loc["C(target):C(source)", "sum_sq"], rel=1e-10
    )
    assert ours.ss_residual == pytest.approx(table.loc["Residual", "sum_sq"], rel=1e-10)
    assert ours.df_interaction == int(table.loc["C(target):C(source)", "df"])
    assert ours.df_residual == int(table.loc["Residual", "df"])
    assert ours.share_interaction is not None
    total = ours.share_target + ours.share_source + ours.share_interaction + ours.share_residual
    assert total == pytest.approx(1.0, abs=1e-12)


def _on_grid(frame: pd.DataFrame) -> pd.DataFrame:
    # values on a 1/256 grid below 2^7 stay exact after adding 1e9 or 1e12
    return frame.assign(y=np.round(frame.y * 256) / 256)


def _f(ss: float, df: int, ss_residual: float, df_residual: int) -> float:
    return (ss / df) / (ss_residual / df_residual)


@pytest.mark.parametrize("offset", [1e9, -1e12])
@pytest.mark.parametrize("design", ["one_per_cell", "missing_cells", "balanced", "unbalanced"])
def test_a_huge_offset_gives_the_shares_and_f_of_the_unshifted_data(
    design: str, offset: float
) -> None:
    rng = np.random.default_rng(5)
    replicates = {
        "one_per_cell": np.ones((6, 5)),
        "missing_cells": np.where(rng.random((6, 5)) < 0.15, 0, 1),
        "balanced": np.full((6, 5), 3),
        "unbalanced": rng.integers(1, 5, (6, 5)),
    }[design]
    frame = _on_grid(_grid(6, 5, replicates, 6))
    replicated = len(frame) > np.count_nonzero(replicates)
    formula = "y ~ C(target) * C(source)" if replicated else "y ~ C(target) + C(source)"
    table = _statsmodels(frame, formula)  # on the unshifted data
    ours = two_way_variance_decomposition(frame.y + offset, frame.target, frame.source)
    assert ours.replicated == replicated
    total = float(table.sum_sq.sum())
    expected = {"C(target)": ours.share_target, "C(source)": ours.share_source}
    expected["Residual"] = ours.share_residual
    if replicated:
        assert ours.share_interaction is not None
        expected["C(target):C(source)"] = ours.share_interaction
    for term, share in expected.items():
        assert share == pytest.approx(table.loc[term, "sum_sq"] / total, rel=1e-9), term
    residual = (ours.ss_residual, ours.df_residual)
    assert _f(ours.ss_target, ours.df_target, *residual) == pytest.approx(
        table.loc["C(target)", "F"], rel=1e-9
    )
    assert _f(ours.ss_source, ours.df_source, *residual) == pytest.approx(
        table.loc["C(source)", "F"], rel=1e-9
    )
    if replicated:
        assert ours.ss_interaction is not None and ours.df_interaction is not None
        assert _f(ours.ss_interaction, ours.df_interaction, *residual) == pytest.approx(
            table.loc["C(target):C(source)", "F"], rel=1e-9
        )


def test_constant_values_give_nan_shares() -> None:
    result = two_way_variance_decomposition(np.ones(4), [0, 0, 1, 1], [0, 1, 0, 1])
    assert result.ss_total == 0.0 and np.isnan(result.share_target)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda: one_way_anova([1.0, 2.0, 3.0], [0, 0, 0]),
            "groups must have at least 2 distinct labels, got 1",
        ),
        (
            lambda: one_way_anova([1.0, 2.0], [0, 1]),
            r"values must have more entries than groups \(n = 2, groups = 2\)",
        ),
        (lambda: one_way_anova([1.0, 2.0, 3.0], [0, 1]), "groups must have length 3, got 2"),
        (
            lambda: two_way_variance_decomposition([1.0, 2.0], [0, 0], [0, 1]),
            "target must have at least 2 levels, got 1",
        ),
        (
            lambda: two_way_variance_decomposition([1.0, 2.0], [0, 1], [1, 1]),
            "source must have at least 2 levels, got 1",
        ),
        (
            lambda: two_way_variance_decomposition([1.0, np.nan], [0, 1], [0, 1]),
            "values must contain only finite values",
        ),
        (
            lambda: two_way_variance_decomposition([1.0, 2.0], [0, 1], [0]),
            "source must have length 2, got 1",
        ),
    ],
)
def test_variance_errors(call: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        call()  # type: ignore[operator]
