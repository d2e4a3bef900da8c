"""Weighted Spearman correlation for a unit-major chunk of draws.

Spearman is the weighted Pearson correlation of weighted mid-ranks (see
`ranks`). Everything is computed on twice the centred rank,
d = 2 (rank - (N + 1)/2) = 2C - t - N, where C is the cumulative weight
through a unit's tie group in sorted order, t the group's weight and N the
draw's total weight. For integer weights d is an integer, and

    sum_i w_i d_i^2 = (N^3 - sum_g t_g^3) / 3

is exact, so a draw is degenerate (a variable with a single distinct value
carrying weight) exactly when this is 0. For real-valued weights the test
is "<= 1e-12 N^3", which only flags a draw whose second-largest tie group
carries less than ~3e-13 of the weight.

The outcome y is prepared once per chunk (`prepare_outcome`) and shared by
every predictor correlated with it, e.g. the claim's and the baseline's
predictions in `beats_baseline`.

Chunks are (n, b): row i is unit i, column r is draw r.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .ranks import (
    TieStructure,
    build_tie_structure,
    cumulative_in_order,
    cumulative_rows,
    doubled_centred_group_ranks,
    sum_over_groups,
)
from .validation import BoolArray, FloatArray

_DEGENERATE_TOLERANCE = 1e-12


@dataclass(frozen=True, eq=False)
class SpearmanPair:
    """Sort structures of a predictor and an outcome, built once per statistic.

    Attributes:
        predictor: tie structure of the predictor, (n,).
        outcome: tie structure of the outcome, (n,), shared between pairs.
    """

    predictor: TieStructure
    outcome: TieStructure


def spearman_pair(predictor: FloatArray, outcome: TieStructure) -> SpearmanPair:
    """Prepare a predictor (n,) against an already prepared outcome."""
    return SpearmanPair(build_tie_structure(predictor), outcome)


@dataclass(frozen=True, eq=False)
class SpearmanChunk:
    """Per-chunk quantities shared by every variable: weights (n, b), N and sum w^3 (b,)."""

    weights: FloatArray
    total: FloatArray
    cube_sum: FloatArray


def spearman_chunk(unit_major_weights: FloatArray) -> SpearmanChunk:
    w = unit_major_weights
    return SpearmanChunk(w, w.sum(axis=0), np.einsum("ij,ij,ij->j", w, w, w))


@dataclass(frozen=True, eq=False)
class PreparedOutcome:
    """The outcome side of the correlations of one chunk.

    Attributes:
        doubled_ranks: (G, b) d per outcome tie group.
        unit_scores: (n, b) d of every unit, in unit order.
        weighted_square: (b,) sum_i w_i^2 d_i.
        weighted_sum: (b,) sum_i w_i d_i (0 up to rounding).
        sum_of_squares: (b,) sum_i w_i d_i^2.
        degenerate: (b,).
    """

    doubled_ranks: FloatArray
    unit_scores: FloatArray
    weighted_square: FloatArray
    weighted_sum: FloatArray
    sum_of_squares: FloatArray
    degenerate: BoolArray


def _sum_of_squares(chunk: SpearmanChunk, cubes: FloatArray) -> tuple[FloatArray, BoolArray]:
    cubed_total = chunk.total**3
    sum_of_squares = (cubed_total - cubes) / 3.0
    return sum_of_squares, sum_of_squares <= _DEGENERATE_TOLERANCE * cubed_total


def prepare_outcome(ties: TieStructure, chunk: SpearmanChunk) -> PreparedOutcome:
    group_totals = sum_over_groups(ties, chunk.weights)
    doubled = doubled_centred_group_ranks(group_totals, chunk.total)
    unit_scores = np.take(doubled, ties.group_of_unit, axis=0)
    w = chunk.weights
    weighted_square = np.einsum("ij,ij,ij->j", w, w, unit_scores)
    weighted_sum = np.einsum("ij,ij->j", doubled, group_totals)
    if ties.has_ties:
        cubes = np.einsum("ij,ij,ij->j", group_totals, group_totals, group_totals)
    else:
        cubes = chunk.cube_sum
    sum_of_squares, degenerate = _sum_of_squares(chunk, cubes)
    return PreparedOutcome(
        doubled, unit_scores, weighted_square, weighted_sum, sum_of_squares, degenerate
    )


def correlate(pair: SpearmanPair, outcome: PreparedOutcome, chunk: SpearmanChunk) -> FloatArray:
    """Weighted Spearman correlation of the pair's predictor with the outcome, (b,).

    sum_i w_i d_i e_i (d: predictor, e: outcome) is, without ties in the
    predictor, 2 sum_i C_i w_i e_i - sum_i w_i^2 e_i - N sum_i w_i e_i, and
    with ties sum_g (2 C_g - t_g) P_g - N sum_i w_i e_i, where P_g sums
    w_i e_i over the predictor's tie group g.
    """
    ties = pair.predictor
    if ties.has_ties:
        group_totals = sum_over_groups(ties, chunk.weights)
        grouped = sum_over_groups(ties, chunk.weights * outcome.unit_scores)
        doubled = cumulative_rows(group_totals)
        doubled *= 2.0
        doubled -= group_totals
        cross = np.einsum("ij,ij->j", doubled, grouped)
        cubes = np.einsum("ij,ij,ij->j", group_totals, group_totals, group_totals)
    else:
        cumulative = cumulative_in_order(chunk.weights, ties.order)
        cross = 2.0 * np.einsum("ij,ij,ij->j", cumulative, chunk.weights, outcome.unit_scores)
        cross -= outcome.weighted_square
        cubes = chunk.cube_sum
    cross -= chunk.total * outcome.weighted_sum
    sum_of_squares, degenerate = _sum_of_squares(chunk, cubes)
    with np.errstate(invalid="ignore", divide="ignore"):
        values = cross / np.sqrt(sum_of_squares * outcome.sum_of_squares)
    values = np.clip(values, -1.0, 1.0)
    values[degenerate | outcome.degenerate] = np.nan
    return values
