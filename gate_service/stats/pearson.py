"""Weighted Pearson correlation for a unit-major chunk of draws.

A correlation does not change when a variable is shifted or multiplied by a
positive number, so each variable is brought to a safe range before any
product is formed:

1. scale by the power of two at its largest magnitude, so |x| < 1 (exact:
   only the exponent changes), then shift by its lower median, a data value
   (exact for values within a factor 2 of it, so a large common offset such
   as 1e12 + small cancels without rounding), so |x| < 2;
2. centre per draw on the draw's weighted mean (two-pass), then sum
   products. Squares are at most 4, so nothing overflows (raw x near 1e200
   gave inf / inf = NaN), and the sums are of the order of the variable's
   spread relative to its largest value, so they do not underflow either
   (raw x near 1e-188 gave 0 / 0 = NaN, near 1e-160 inf, clipped to r = 1);
3. a draw whose sum of squares is still tiny (its units spread over less
   than ~1e-75 of the variable's range, e.g. it holds only the two smallest
   of 1e-30, 2e-30, 1) is recomputed on its own units, scaled by their own
   largest magnitude.

A draw is degenerate when a variable is constant over the units with
positive weight, tested exactly on the raw values (min == max over those
units), not by a variance threshold; it is NaN at any magnitude.

Chunks are (n, b): row i is unit i, column r is draw r.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .validation import BoolArray, FloatArray

# a draw's sum of squares below this is recomputed on its own scale (step 3);
# two sums above it have a product far from underflow
_TINY_SUM_OF_SQUARES = 2.0**-500


@dataclass(frozen=True, eq=False)
class CentredValues:
    """One variable, brought to a safe range and centred per draw.

    The scale and shift are positive affine maps of the variable (per draw
    only where step 3 of the module docstring applies), so correlations of
    these values equal those of the raw values.

    Attributes:
        centred: (n, b) scaled value minus the draw's weighted mean.
        weighted: (n, b) weight x centred value.
        sum_of_squares: (b,) sum of weight x centred^2.
        degenerate: (b,) constant over the units with positive weight.
    """

    centred: FloatArray
    weighted: FloatArray
    sum_of_squares: FloatArray
    degenerate: BoolArray


def _power_of_two_exponent(peak: FloatArray) -> np.ndarray:
    """e with peak / 2^e in [0.5, 1); 0 where peak is 0."""
    _, exponent = np.frexp(peak)
    return exponent


def standardise(values: FloatArray) -> FloatArray:
    """`values` (n,) mapped into (-2, 2) by a positive affine map (step 1)."""
    exponent = _power_of_two_exponent(np.max(np.abs(values)))
    scaled = np.ldexp(values, -exponent)
    middle = (scaled.shape[0] - 1) // 2
    return scaled - np.partition(scaled, middle)[middle]


def _centre_each(
    values: FloatArray, weights: FloatArray, total: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Centred, weighted and sum of squares of `values` (n,) or (n, b) under `weights` (n, b)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        if values.ndim == 1:
            means = (values @ weights) / total
            centred = values[:, np.newaxis] - means[np.newaxis, :]
        else:
            means = np.einsum("ij,ij->j", values, weights) / total
            centred = values - means[np.newaxis, :]
    weighted = centred * weights
    return centred, weighted, np.einsum("ij,ij->j", weighted, centred)


def _rescale_draws(
    values: FloatArray, weights: FloatArray, total: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Step 3 for the draws of `weights` (n, k): each scaled by its own units' largest |value|."""
    positive = weights > 0
    peak = np.where(positive, np.abs(values)[:, np.newaxis], 0.0).max(axis=0)
    exponent = _power_of_two_exponent(peak)
    with np.errstate(over="ignore"):
        scaled = np.ldexp(values[:, np.newaxis], -exponent[np.newaxis, :])
    # units outside the draw may overflow at the draw's scale; they carry no weight
    scaled = np.where(positive, scaled, 0.0)
    return _centre_each(scaled, weights, total)


def centre(values: FloatArray, weights: FloatArray, total: FloatArray) -> CentredValues:
    """Centre `values` (n,) under each draw of `weights` (n, b) with totals (b,)."""
    centred, weighted, sum_of_squares = _centre_each(standardise(values), weights, total)
    positive = weights > 0
    low = np.where(positive, values[:, np.newaxis], np.inf).min(axis=0)
    high = np.where(positive, values[:, np.newaxis], -np.inf).max(axis=0)
    degenerate = ~(low < high)
    tiny = np.flatnonzero(~degenerate & (sum_of_squares < _TINY_SUM_OF_SQUARES))
    if tiny.size:
        (centred[:, tiny], weighted[:, tiny], sum_of_squares[tiny]) = _rescale_draws(
            values, weights[:, tiny], total[tiny]
        )
    return CentredValues(
        centred=centred,
        weighted=weighted,
        sum_of_squares=sum_of_squares,
        degenerate=degenerate,
    )


def correlate(first: CentredValues, second: CentredValues) -> FloatArray:
    """Weighted Pearson correlation per draw, (b,); NaN where degenerate."""
    cross = np.einsum("ij,ij->j", first.weighted, second.centred)
    with np.errstate(invalid="ignore", divide="ignore"):
        values = cross / (np.sqrt(first.sum_of_squares) * np.sqrt(second.sum_of_squares))
    # |r| exceeds 1 only by rounding here: the scaling leaves no overflow to hide
    values = np.clip(values, -1.0, 1.0)
    values[first.degenerate | second.degenerate] = np.nan
    return values
