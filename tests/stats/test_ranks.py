"""Weighted mid-ranks against scipy.stats.rankdata of the expanded resample."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from gate_service.stats import tie_structure, weighted_midranks

FAST = settings(max_examples=50, deadline=None, database=None)


def test_hand_computed_ranks_with_ties_and_a_zero_weight() -> None:
    # expanded resample [3, 3, 1]: the 1 has rank 1, the two 3s share rank 2.5;
    # unit 2 (a 3 with weight 0) gets the rank its value would have
    result = weighted_midranks([3.0, 1.0, 3.0], [[2, 1, 0]])
    np.testing.assert_array_equal(result.ranks, [[2.5, 1.0, 2.5]])
    np.testing.assert_array_equal(result.total_weight, [3.0])
    np.testing.assert_array_equal(result.n_positive_groups, [2])


def test_hand_computed_ranks_of_several_rows() -> None:
    values = [10.0, 20.0, 20.0, 30.0]
    result = weighted_midranks(values, [[1, 1, 1, 1], [0, 2, 1, 1], [4, 0, 0, 0]])
    np.testing.assert_array_equal(
        result.ranks,
        [
            [1.0, 2.5, 2.5, 4.0],  # plain mid-ranks
            [0.5, 2.0, 2.0, 4.0],  # expanded [20, 20, 20, 30]: 20s share rank 2
            [2.5, 4.5, 4.5, 4.5],  # expanded [10, 10, 10, 10]: one tie group
        ],
    )
    np.testing.assert_array_equal(result.n_positive_groups, [3, 2, 1])


@FAST
@given(
    data=st.lists(st.integers(0, 5), min_size=2, max_size=25),
    seed=st.integers(0, 2**32 - 1),
)
def test_ranks_equal_rankdata_of_the_expanded_resample(data: list[int], seed: int) -> None:
    values = np.array(data, dtype=float)
    rng = np.random.default_rng(seed)
    weights = rng.integers(0, 4, size=(5, values.shape[0]))
    weights[:, 0] += 1
    result = weighted_midranks(values, weights)
    for row, ranks in zip(weights, result.ranks, strict=True):
        expanded = np.repeat(values, row)
        expected = stats.rankdata(expanded)
        np.testing.assert_array_equal(np.repeat(ranks, row), expected)


def test_tie_structure() -> None:
    ties = tie_structure([2.0, 1.0, 2.0, 5.0])
    np.testing.assert_array_equal(ties.order, [1, 0, 2, 3])
    np.testing.assert_array_equal(ties.group_of_unit, [1, 0, 1, 2])
    np.testing.assert_array_equal(ties.group_starts, [0, 1, 3])
    assert ties.n_groups == 3
    assert ties.has_ties
    assert not tie_structure([1.0, 2.0]).has_ties


@pytest.mark.parametrize(
    ("values", "weights", "message"),
    [
        ([1.0, np.nan], [[1, 1]], "values must contain only finite values"),
        ([[1.0, 2.0]], [[1, 1]], "values must be one-dimensional"),
        ([1.0, 2.0], [[1, 1, 1]], "weights must have 2 columns"),
        ([1.0, 2.0], [[1, -1]], "weights must be non-negative"),
        ([1.0, 2.0], [[1, np.inf]], "weights must contain only finite values"),
        ([1.0, 2.0], [[[1, 1]]], r"weights must have shape \(b, n\)"),
        (["a", "b"], [[1, 1]], "values must be an array of real numbers"),
    ],
)
def test_midrank_errors(values: object, weights: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        weighted_midranks(values, weights)  # type: ignore[arg-type]


def test_tie_structure_error() -> None:
    with pytest.raises(ValueError, match="values must not be empty"):
        tie_structure([])
