"""Weighted statistics evaluated for every draw of a weight chunk at once.

A weight chunk W has shape (b, n): row r is one bootstrap draw, W[r, i] the
number of times unit i appears in it. Each statistic maps W to (b,) values,
equal to the plain statistic computed on the expanded resample
(``np.repeat(data, W[r])``): `np.mean`, `np.corrcoef`, or
`scipy.stats.spearmanr` (weighted Pearson of weighted mid-ranks).

Degenerate draws: a draw whose statistic is undefined yields NaN for that
draw. For a correlation that is a draw in which a variable takes a single
distinct value among the units with positive weight (e.g. a resample with
one distinct outcome, or a constant input); for any statistic, a draw of
total weight 0 (possible under ``crossed``). Callers count and drop them;
`bootstrap_statistic` reports the count as ``n_degenerate``.

The statistic objects (`MeanStatistic`, `CorrelationStatistic`,
`CorrelationStatistic`) hold the data and its sort order, so each
variable is sorted once, not once per draw or per chunk; they are the
callables `bootstrap_statistic` consumes. Internally a chunk is handled
unit-major, (n, b), after one transposing copy.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from . import pearson, spearman
from .validation import (
    BoolArray,
    FloatArray,
    as_float_vector,
    as_weight_matrix,
    check_choice,
    read_only,
)

CorrelationKind = Literal["spearman", "pearson"]
CORRELATION_KINDS: tuple[str, ...] = ("spearman", "pearson")


@dataclass(frozen=True, eq=False)
class WeightedValues:
    """A weighted statistic for each of b draws.

    Attributes:
        values: (b,) the statistic per draw; NaN where degenerate.
        degenerate: (b,) True where the statistic is undefined for that draw.
        n_degenerate: number of True entries in `degenerate`.
    """

    values: FloatArray
    degenerate: BoolArray
    n_degenerate: int


def unit_major(weights: ArrayLike, n: int) -> FloatArray:
    """Weights (b, n) -> float64 (n, b), C-contiguous (one transposing copy).

    Only the shape is checked: this is the per-chunk path of the engine,
    whose weights are valid by construction.
    """
    matrix = np.asarray(weights)
    if matrix.ndim != 2 or matrix.shape[1] != n:
        raise ValueError(f"weights must have shape (b, {n}), got {matrix.shape}")
    if matrix.dtype == np.float64 and matrix.T.flags.c_contiguous:
        return matrix.T
    result = np.empty((n, matrix.shape[0]), dtype=np.float64)
    result[...] = matrix.T
    return result


def _mean(values: FloatArray, weights: FloatArray) -> FloatArray:
    total = weights.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        means = (values @ weights) / total
    means[total <= 0] = np.nan
    return means


@dataclass(frozen=True, eq=False)
class MeanStatistic:
    """Weighted mean of `values` (n,) per draw: callable (b, n) weights -> (b,).

    NaN for a draw of total weight 0.
    """

    values: FloatArray

    @property
    def n_units(self) -> int:
        return int(self.values.shape[0])

    def __call__(self, weights: ArrayLike) -> FloatArray:
        return _mean(self.values, unit_major(weights, self.n_units))


@dataclass(frozen=True, eq=False)
class CorrelationStatistic:
    """corr(a_k, y) for one or two predictors against one outcome, per draw.

    With predictors (a,) the value is corr(a, y); with (a, b) it is
    corr(a, y) - corr(b, y) under the same weights: the `beats_baseline`
    contrast (claim predictions a, baseline predictions b, outcome y).
    Callable: (b, n) weights -> (b,); NaN where any correlation involved is
    degenerate. Build it with `correlation_statistic` or
    `correlation_difference_statistic`.

    Attributes:
        predictors: one or two arrays of shape (n,).
        outcome: (n,).
        kind: "spearman" | "pearson".
    """

    predictors: tuple[FloatArray, ...]
    outcome: FloatArray
    kind: CorrelationKind
    _plan: spearman.SpearmanPlan

    @property
    def n_units(self) -> int:
        return int(self.outcome.shape[0])

    def __call__(self, weights: ArrayLike) -> FloatArray:
        matrix = unit_major(weights, self.n_units)
        if self.kind == "spearman":
            values = self._spearman(matrix)
        else:
            values = self._pearson(matrix)
        if len(values) == 1:
            return values[0]
        return values[0] - values[1]

    def _spearman(self, matrix: FloatArray) -> list[FloatArray]:
        """(n, b) unit-major weights in unit order -> one (b,) array per predictor."""
        return spearman.correlations(self._plan, spearman.rows_in_plan_order(self._plan, matrix))

    def _pearson(self, matrix: FloatArray) -> list[FloatArray]:
        total = matrix.sum(axis=0)
        outcome = pearson.centre(self.outcome, matrix, total)
        return [
            pearson.correlate(pearson.centre(predictor, matrix, total), outcome)
            for predictor in self.predictors
        ]


def correlations_of(
    predictors: tuple[FloatArray, ...], outcome: FloatArray, kind: str
) -> CorrelationStatistic:
    """The `CorrelationStatistic` of (n,) predictors and outcome already checked (finite
    float vectors of one length) and a `kind` of ``CORRELATION_KINDS``."""
    return CorrelationStatistic(
        predictors=tuple(read_only(predictor) for predictor in predictors),
        outcome=read_only(outcome),
        kind=kind,  # type: ignore[arg-type]
        _plan=spearman.spearman_plan(predictors, outcome),
    )


def mean_statistic(values: ArrayLike) -> MeanStatistic:
    """The weighted-mean statistic of `values`, shape (n,)."""
    return MeanStatistic(read_only(as_float_vector(values, "values", min_size=2)))


def paired_difference_statistic(a: ArrayLike, b: ArrayLike) -> MeanStatistic:
    """The weighted mean of the paired differences a - b (each shape (n,))."""
    first = as_float_vector(a, "a", min_size=2)
    second = as_float_vector(b, "b", n=first.shape[0])
    return MeanStatistic(read_only(first - second))


def correlation_statistic(
    x: ArrayLike, y: ArrayLike, *, kind: str = "spearman"
) -> CorrelationStatistic:
    """The weighted correlation corr(x, y) per draw; x, y of shape (n,).

    kind: "spearman" (weighted Pearson of weighted mid-ranks) or "pearson".
    """
    checked = check_choice(kind, "kind", CORRELATION_KINDS)
    first = as_float_vector(x, "x", min_size=2)
    second = as_float_vector(y, "y", n=first.shape[0])
    return correlations_of((first,), second, checked)


def correlation_difference_statistic(
    a: ArrayLike, b: ArrayLike, y: ArrayLike, *, kind: str = "spearman"
) -> CorrelationStatistic:
    """The statistic corr(a, y) - corr(b, y) per draw; a, b, y of shape (n,)."""
    checked = check_choice(kind, "kind", CORRELATION_KINDS)
    outcome = as_float_vector(y, "y", min_size=2)
    first = as_float_vector(a, "a", n=outcome.shape[0])
    second = as_float_vector(b, "b", n=outcome.shape[0])
    return correlations_of((first, second), outcome, checked)


def _result(values: FloatArray) -> WeightedValues:
    degenerate = np.isnan(values)
    return WeightedValues(
        values=read_only(values),
        degenerate=read_only(degenerate),
        n_degenerate=int(np.count_nonzero(degenerate)),
    )


def weighted_mean(values: ArrayLike, weights: ArrayLike) -> WeightedValues:
    """Weighted mean per draw.

    Args:
        values: (n,) finite reals.
        weights: (b, n) or (n,) non-negative weights.

    Returns:
        `WeightedValues` with values of shape (b,); NaN where a row's total weight is 0.
    """
    vector = as_float_vector(values, "values")
    matrix = as_weight_matrix(weights, "weights", n=vector.shape[0])
    return _result(_mean(vector, np.ascontiguousarray(matrix.T)))


def _weighted_correlation(
    x: ArrayLike, y: ArrayLike, weights: ArrayLike, kind: str
) -> WeightedValues:
    first = as_float_vector(x, "x", min_size=2)
    second = as_float_vector(y, "y", n=first.shape[0])
    matrix = as_weight_matrix(weights, "weights", n=first.shape[0])
    return _result(correlations_of((first,), second, kind)(matrix))


def weighted_pearson(x: ArrayLike, y: ArrayLike, weights: ArrayLike) -> WeightedValues:
    """Weighted Pearson correlation per draw.

    Args:
        x, y: (n,) finite reals.
        weights: (b, n) or (n,) non-negative weights.

    Returns:
        `WeightedValues` (b,): with integer weights, `np.corrcoef` of the
        expanded resample; NaN where x or y is constant over the units with
        positive weight.
    """
    return _weighted_correlation(x, y, weights, "pearson")


def weighted_spearman(x: ArrayLike, y: ArrayLike, weights: ArrayLike) -> WeightedValues:
    """Weighted Spearman correlation per draw: weighted Pearson of weighted mid-ranks.

    Args:
        x, y: (n,) finite reals; ties allowed.
        weights: (b, n) or (n,) non-negative weights.

    Returns:
        `WeightedValues` (b,): with integer weights, `scipy.stats.spearmanr`
        of the expanded resample; NaN where x or y has a single distinct
        value among the units with positive weight.
    """
    return _weighted_correlation(x, y, weights, "spearman")
