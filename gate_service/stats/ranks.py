"""Weighted mid-ranks, computed for every draw of a chunk with one sort.

With integer weights w (a resample in which unit i appears w[i] times), the
mid-rank that `scipy.stats.rankdata` gives each copy of unit i in the
expanded resample is

    rank_i = (weight strictly below x_i) + (weight tied with x_i) / 2 + 1/2.

The values are sorted once (`tie_structure`); for a chunk of draws the
weights are summed per tie group and cumulated along the sorted order
(for a variable without ties, directly in sort order without gathering).
Units with weight 0 get the rank their value would have; their weight
removes them from every sum.

Layout: internally a chunk is held unit-major, shape (n, b), so that the
cumulative sum over units is a loop of vectorised row additions across the
b draws (numpy's own cumsum along either axis is two to four times slower).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .validation import FloatArray, IntArray, as_float_vector, as_weight_matrix, read_only


@dataclass(frozen=True, eq=False)
class TieStructure:
    """Sort order and tie groups of one variable of shape (n,).

    Attributes:
        n_units: n.
        order: (n,) stable argsort of the values.
        group_of_unit: (n,) tie-group index of each unit; groups are numbered
            0..G-1 in increasing order of value.
        group_starts: (G,) position in sorted order where each group starts.
        n_groups: G, the number of distinct values.
    """

    n_units: int
    order: IntArray
    group_of_unit: IntArray
    group_starts: IntArray
    n_groups: int

    @property
    def has_ties(self) -> bool:
        return self.n_groups < self.n_units


@dataclass(frozen=True, eq=False)
class WeightedMidranks:
    """Mid-ranks of one variable under each of b weight rows.

    Attributes:
        ranks: (b, n) mid-rank of each unit within each draw.
        total_weight: (b,) N, the size of each expanded resample.
        n_positive_groups: (b,) number of distinct values carrying weight; a
            draw with fewer than 2 has zero rank variance.
    """

    ranks: FloatArray
    total_weight: FloatArray
    n_positive_groups: IntArray


def tie_structure(values: ArrayLike) -> TieStructure:
    """Sort `values` (shape (n,), finite) once and find its tie groups."""
    return build_tie_structure(as_float_vector(values, "values"))


def build_tie_structure(values: FloatArray) -> TieStructure:
    """`tie_structure` for an already validated float64 vector of shape (n,)."""
    order = np.argsort(values, kind="stable").astype(np.int64)
    ordered = values[order]
    new_group = np.empty(values.shape[0], dtype=bool)
    new_group[0] = True
    np.not_equal(ordered[1:], ordered[:-1], out=new_group[1:])
    group_starts = np.flatnonzero(new_group).astype(np.int64)
    group_of_unit = np.empty(values.shape[0], dtype=np.int64)
    group_of_unit[order] = np.cumsum(new_group) - 1
    return TieStructure(
        n_units=values.shape[0],
        order=read_only(order),
        group_of_unit=read_only(group_of_unit),
        group_starts=read_only(group_starts),
        n_groups=int(group_starts.shape[0]),
    )


def sum_over_groups(ties: TieStructure, unit_major: FloatArray) -> FloatArray:
    """Per-group sums in value order: (n, b) unit-major rows -> (G, b).

    (A matrix product with the group indicator is faster single-threaded,
    but multi-threaded BLAS on a shared machine made it several times
    slower, so the gather + `np.add.reduceat` stays.)
    """
    ordered = np.take(unit_major, ties.order, axis=0)
    if not ties.has_ties:
        return ordered
    return np.add.reduceat(ordered, ties.group_starts, axis=0)


_LOOP_MIN_WIDTH = 256


def cumulative_rows(matrix: FloatArray) -> FloatArray:
    """Inclusive cumulative sum down the rows of an (m, b) array, as a new array.

    For wide chunks a Python loop of row additions (vectorised over the b
    draws) is about twice as fast as np.cumsum along either axis; for
    narrow ones the loop's per-row overhead dominates and np.cumsum is used.
    """
    if matrix.shape[1] < _LOOP_MIN_WIDTH:
        return np.cumsum(matrix, axis=0)
    result = np.empty_like(matrix)
    result[0] = matrix[0]
    out_rows = list(result)
    for previous, current, row in zip(out_rows, out_rows[1:], matrix[1:], strict=False):
        np.add(previous, row, out=current)
    return result


def cumulative_in_order(
    matrix: FloatArray, order: IntArray, *, out: FloatArray | None = None
) -> FloatArray:
    """Cumulative sums of the rows of an (m, b) array taken in `order`, left in row order.

    result[order[k]] = matrix[order[0]] + ... + matrix[order[k]]: the weight
    at or below each unit in the sort order, without gathering the weights
    into sorted order first. `out`, an (m, b) float array not overlapping
    `matrix`, receives the result when given (a bootstrap reuses one
    across chunks).
    """
    result = np.empty_like(matrix) if out is None else out
    if matrix.shape[1] < _LOOP_MIN_WIDTH:
        result[order] = np.cumsum(np.take(matrix, order, axis=0), axis=0)
        return result
    source, target = list(matrix), list(result)
    first = int(order[0])
    result[first] = matrix[first]
    previous = target[first]
    for index in order[1:].tolist():
        current = target[index]
        np.add(previous, source[index], out=current)
        previous = current
    return result


def doubled_centred_group_ranks(group_totals: FloatArray, total: FloatArray) -> FloatArray:
    """2 (rank - (N + 1)/2) per tie group: (G, b) group weights, (b,) N -> (G, b).

    With C the cumulative weight through a group and t its weight, the
    mid-rank is C - (t - 1)/2 and the mean rank is (N + 1)/2, so twice the
    centred rank is 2C - t - N: an integer when the weights are.
    """
    doubled = cumulative_rows(group_totals)
    doubled *= 2.0
    doubled -= group_totals
    doubled -= total[np.newaxis, :]
    return doubled


def weighted_midranks(values: ArrayLike, weights: ArrayLike) -> WeightedMidranks:
    """Weighted mid-ranks of `values` under each weight row.

    Args:
        values: (n,) finite reals.
        weights: (b, n) or (n,) non-negative weights (integers reproduce
            `scipy.stats.rankdata` on the expanded resample).

    Returns:
        `WeightedMidranks` with ranks of shape (b, n).
    """
    vector = as_float_vector(values, "values")
    matrix = as_weight_matrix(weights, "weights", n=vector.shape[0])
    ties = build_tie_structure(vector)
    unit_major = np.ascontiguousarray(matrix.T)
    total = unit_major.sum(axis=0)
    group_totals = sum_over_groups(ties, unit_major)
    group_ranks = 0.5 * (doubled_centred_group_ranks(group_totals, total) + total + 1.0)
    ranks = np.take(group_ranks, ties.group_of_unit, axis=0).T
    return WeightedMidranks(
        ranks=read_only(np.ascontiguousarray(ranks)),
        total_weight=read_only(total),
        n_positive_groups=read_only(np.count_nonzero(group_totals, axis=0).astype(np.int64)),
    )
