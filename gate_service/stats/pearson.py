"""Weighted Pearson correlation for a unit-major chunk of draws.

Two-pass (centre by each draw's weighted mean, then sum products), so a
draw whose mean is far from zero loses no precision. A draw is degenerate
when a variable is constant over the units with positive weight, tested
exactly (min == max over those units), not by a variance threshold.

Chunks are (n, b): row i is unit i, column r is draw r.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .validation import BoolArray, FloatArray


@dataclass(frozen=True, eq=False)
class CentredValues:
    """One variable centred per draw.

    Attributes:
        centred: (n, b) value minus the draw's weighted mean.
        weighted: (n, b) weight x centred value.
        sum_of_squares: (b,) sum of weight x centred^2.
        degenerate: (b,) constant over the units with positive weight.
    """

    centred: FloatArray
    weighted: FloatArray
    sum_of_squares: FloatArray
    degenerate: BoolArray


def centre(values: FloatArray, weights: FloatArray, total: FloatArray) -> CentredValues:
    """Centre `values` (n,) under each draw of `weights` (n, b) with totals (b,)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        means = (values @ weights) / total
    centred = values[:, np.newaxis] - means[np.newaxis, :]
    weighted = centred * weights
    positive = weights > 0
    low = np.where(positive, values[:, np.newaxis], np.inf).min(axis=0)
    high = np.where(positive, values[:, np.newaxis], -np.inf).max(axis=0)
    return CentredValues(
        centred=centred,
        weighted=weighted,
        sum_of_squares=np.einsum("ij,ij->j", weighted, centred),
        degenerate=~(low < high),
    )


def correlate(first: CentredValues, second: CentredValues) -> FloatArray:
    """Weighted Pearson correlation per draw, (b,); NaN where degenerate."""
    cross = np.einsum("ij,ij->j", first.weighted, second.centred)
    with np.errstate(invalid="ignore", divide="ignore"):
        values = cross / np.sqrt(first.sum_of_squares * second.sum_of_squares)
    values = np.clip(values, -1.0, 1.0)
    values[first.degenerate | second.degenerate] = np.nan
    return values
