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

With integer weights every sum below is a sum of integers far below 2^53,
so it is exact in float64 whatever the order of summation: the values do
not depend on the layout, the chunk size or the order of the units.

A `SpearmanPlan` holds the sort structures of one outcome and its
predictors, built once. A chunk given to `correlations` holds its units in
the plan's `unit_order`, the outcome's sort order (`rows_in_plan_order`
rearranges any chunk; the bootstrap engine draws chunks in that order
directly), so the outcome's tie groups are contiguous row ranges and its
ranks need no gather. The outcome is prepared once per chunk and shared by
every predictor, e.g. the claim's and the baselines' predictions in
`beats_baseline`.

Chunks are (n, b): row k is unit ``unit_order[k]``, column r is draw r.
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
)
from .validation import FloatArray, IntArray, read_only

_DEGENERATE_TOLERANCE = 1e-12
# outcome groups up to this many are scaled by a loop of row-block products;
# beyond it one repeat of the group ranks is cheaper than the loop's calls
_GROUP_LOOP_MAX = 64
# With integer weights and every draw's total N below this, each cumulative
# weight (<= N), each product w_i C_i and each per-group sum of them (<= N^2)
# is an integer below 2^24, exact in float32: the cumulative sums and the
# per-group sums then run on half the bytes and give the same integers.
_NARROW_TOTAL = 4096


@dataclass(frozen=True, eq=False)
class SpearmanPlan:
    """Sort structures of an outcome and its predictors, in the outcome's order.

    Attributes:
        unit_order: (n,) stable sort order of the outcome; row k of a chunk
            is unit ``unit_order[k]``.
        outcome: tie structure of the outcome taken in `unit_order` (its
            order is the identity, its groups contiguous row ranges).
        outcome_bounds: (start, stop) rows of each outcome tie group.
        predictors: tie structure of each predictor taken in `unit_order`.
    """

    unit_order: IntArray
    outcome: TieStructure
    outcome_bounds: tuple[tuple[int, int], ...]
    predictors: tuple[TieStructure, ...]

    @property
    def n_units(self) -> int:
        return self.outcome.n_units


def spearman_plan(predictors: tuple[FloatArray, ...], outcome: FloatArray) -> SpearmanPlan:
    """Sort the outcome (n,) and each predictor (n,) once."""
    unit_order = read_only(np.argsort(outcome, kind="stable").astype(np.int64))
    ordered = build_tie_structure(outcome[unit_order])
    stops = np.append(ordered.group_starts[1:], ordered.n_units)
    bounds = tuple(zip(ordered.group_starts.tolist(), stops.tolist(), strict=True))
    return SpearmanPlan(
        unit_order=unit_order,
        outcome=ordered,
        outcome_bounds=bounds,
        predictors=tuple(build_tie_structure(values[unit_order]) for values in predictors),
    )


def rows_in_plan_order(plan: SpearmanPlan, unit_major_weights: FloatArray) -> FloatArray:
    """Unit-major weights (n, b) in unit order -> (n, b) in the plan's row order."""
    return np.take(unit_major_weights, plan.unit_order, axis=0)


class Workspace:
    """Scratch arrays reused across the chunks of one bootstrap.

    Reusing them saves a page fault per 4 KiB per chunk (a fresh 6 MB array
    per temporary per chunk cost about a fifth of the run). Not thread-safe:
    one workspace per bootstrap call.
    """

    def __init__(self) -> None:
        self._arrays: dict[tuple[str, str], np.ndarray] = {}

    def get(self, name: str, shape: tuple[int, int], dtype: type = np.float64) -> FloatArray:
        """A C-contiguous array of `shape` and `dtype` (contents undefined)."""
        size = shape[0] * shape[1]
        key = (name, np.dtype(dtype).str)
        flat = self._arrays.get(key)
        if flat is None or flat.shape[0] < size:
            flat = np.empty(size, dtype=dtype)
            self._arrays[key] = flat
        return flat[:size].reshape(shape)


def _sum_of_squares(total: FloatArray, cubes: FloatArray) -> tuple[FloatArray, np.ndarray]:
    cubed_total = total**3
    sum_of_squares = (cubed_total - cubes) / 3.0
    return sum_of_squares, sum_of_squares <= _DEGENERATE_TOLERANCE * cubed_total


def _cubes(matrix: FloatArray) -> FloatArray:
    return np.einsum("ij,ij,ij->j", matrix, matrix, matrix)


def _gathered(matrix: FloatArray, order: IntArray, workspace: Workspace, name: str) -> FloatArray:
    out = workspace.get(name, matrix.shape)
    # mode="clip" lets take write straight into `out` (mode="raise" buffers)
    return np.take(matrix, order, axis=0, out=out, mode="clip")


def _segment_dots(
    first: FloatArray,
    second: FloatArray,
    plan: SpearmanPlan,
    space: Workspace,
    name: str,
    dtype: type = np.float64,
) -> FloatArray:
    """sum_{i in g} first_i second_i per outcome tie group g: (n, b) twice -> (G, b)."""
    outcome = plan.outcome
    if outcome.n_groups <= _GROUP_LOOP_MAX:
        out = space.get(name, (outcome.n_groups, first.shape[1]), dtype)
        for group, (start, stop) in enumerate(plan.outcome_bounds):
            np.einsum("ij,ij->j", first[start:stop], second[start:stop], out=out[group])
        return out
    product = np.multiply(first, second, out=space.get(name + ".product", first.shape, dtype))
    return np.add.reduceat(product, outcome.group_starts, axis=0)


def correlations(
    plan: SpearmanPlan,
    weights: FloatArray,
    workspace: Workspace | None = None,
    *,
    integer_weights: bool = False,
) -> list[FloatArray]:
    """corr(predictor_k, outcome) per draw: (n, b) weights in plan order -> k arrays (b,).

    NaN where either variable is degenerate in that draw. ``integer_weights``
    (the bootstrap's draws) allows the float32 cumulative sums when every
    draw's total is below 4096 (exact, see `_NARROW_TOTAL`); the values are
    the same either way.

    Notation: e = the outcome's d, constant over an outcome tie group g
    (E_g), with group weight T_g. The numerator is sum_i w_i d_i e_i - the
    d's have weighted mean 0, so no centring term is needed. For a
    predictor without ties, d_i = 2 C_i - w_i - N, so

        sum_i w_i d_i e_i = sum_g E_g (2 S_g - Q_g) - N sum_g E_g T_g,

    with S_g = sum_{i in g} w_i C_i and Q_g = sum_{i in g} w_i^2: one
    cumulative sum per predictor and two sums per outcome group, with no
    (n, b) array of outcome ranks. A predictor with ties uses its group
    ranks, sum_h (2 C_h - t_h) Z_h - N sum_i w_i e_i, where Z_h sums
    w_i e_i over its tie group h.
    """
    space = Workspace() if workspace is None else workspace
    w = weights
    outcome = plan.outcome
    total = w.sum(axis=0)
    if outcome.has_ties:
        group_totals = np.add.reduceat(w, outcome.group_starts, axis=0)
    else:
        group_totals = w
    doubled = doubled_centred_group_ranks(group_totals, total)  # E, (G, b)
    weighted_sum = np.einsum("ij,ij->j", doubled, group_totals)  # sum_i w_i e_i
    offset = total * weighted_sum
    cube_sum: FloatArray | None = None
    if outcome.has_ties:
        outcome_cubes = _cubes(group_totals)
        weighted_square = np.einsum(
            "ij,ij->j", doubled, _segment_dots(w, w, plan, space, "squares")
        )
    else:
        cube_sum = outcome_cubes = _cubes(w)
        weighted_square = np.einsum("ij,ij,ij->j", w, w, doubled)  # sum_i w_i^2 e_i
    outcome_squares, outcome_degenerate = _sum_of_squares(total, outcome_cubes)
    scores: FloatArray | None = None  # z = w e unit by unit, for predictors with ties
    narrow: FloatArray | None = None  # w as float32, for the cumulative sums (exact)
    if integer_weights and total.max(initial=0.0) < _NARROW_TOTAL:
        narrow = space.get("narrow", w.shape, np.float32)
        np.copyto(narrow, w)

    values: list[FloatArray] = []
    for ties in plan.predictors:
        if ties.has_ties:
            if scores is None:
                scores = _scores(plan, w, doubled, space)
            predictor_totals = np.add.reduceat(
                _gathered(w, ties.order, space, "gathered"), ties.group_starts, axis=0
            )
            grouped = np.add.reduceat(
                _gathered(scores, ties.order, space, "gathered"), ties.group_starts, axis=0
            )
            ranks = cumulative_rows(predictor_totals)
            ranks *= 2.0
            ranks -= predictor_totals
            cross = np.einsum("ij,ij->j", ranks, grouped)
            cubes = _cubes(predictor_totals)
        else:
            if narrow is not None and outcome.has_ties:
                cumulative = cumulative_in_order(
                    narrow, ties.order, out=space.get("cumulative", w.shape, np.float32)
                )
                below = _segment_dots(narrow, cumulative, plan, space, "below", np.float32)
                cross = np.einsum("ij,ij->j", doubled, below.astype(np.float64))
            elif outcome.has_ties:
                cumulative = cumulative_in_order(
                    w, ties.order, out=space.get("cumulative", w.shape)
                )
                below = _segment_dots(w, cumulative, plan, space, "below")  # S, (G, b)
                cross = np.einsum("ij,ij->j", doubled, below)
            else:
                cumulative = cumulative_in_order(
                    w, ties.order, out=space.get("cumulative", w.shape)
                )
                cross = np.einsum("ij,ij,ij->j", doubled, w, cumulative)
            cross *= 2.0
            cross -= weighted_square
            if cube_sum is None:
                cube_sum = _cubes(w)
            cubes = cube_sum
        cross -= offset
        sum_of_squares, degenerate = _sum_of_squares(total, cubes)
        with np.errstate(invalid="ignore", divide="ignore"):
            value = cross / np.sqrt(sum_of_squares * outcome_squares)
        value = np.clip(value, -1.0, 1.0)
        value[degenerate | outcome_degenerate] = np.nan
        values.append(value)
    return values


def _scores(plan: SpearmanPlan, w: FloatArray, doubled: FloatArray, space: Workspace) -> FloatArray:
    """z_i = w_i e_i, (n, b): each unit's weight times its outcome group's d."""
    outcome = plan.outcome
    scores = space.get("scores", w.shape)
    if not outcome.has_ties:
        np.multiply(w, doubled, out=scores)
    elif outcome.n_groups <= _GROUP_LOOP_MAX:
        for group, (start, stop) in enumerate(plan.outcome_bounds):
            np.multiply(w[start:stop], doubled[group], out=scores[start:stop])
    else:
        sizes = np.diff(outcome.group_starts, append=w.shape[0])
        np.multiply(w, np.repeat(doubled, sizes, axis=0), out=scores)
    return scores
