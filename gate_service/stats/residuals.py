"""The residual of an outcome after its additive main effects of two factors.

For a crossed design (targets x sources) the pair-interaction residual is
y - (mu + a[row] + b[column]), the additive two-way fit by least squares. On
a complete grid with one unit per cell that is y - row mean - column mean +
grand mean; on an incomplete one (ordered pairs without the diagonal) the row
and column means are not orthogonal and only the least-squares fit removes
both main effects, so that is what is computed here, for every design.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .validation import FloatArray, IntArray, as_float_vector, as_level_codes, read_only


@dataclass(frozen=True, eq=False)
class TwoWayResiduals:
    """The additive two-way least-squares fit of y on two factors.

    Attributes:
        residuals: (n,) y minus the fitted main effects.
        fitted: (n,) mu + a[row] + b[column].
        n_parameters: the fit's rank (1 + (L1 - 1) + (L2 - 1) on a connected design).
        r_squared: the share of y's variance the main effects explain.
    """

    residuals: FloatArray
    fitted: FloatArray
    n_parameters: int
    r_squared: float


def two_way_residuals(y: ArrayLike, first: ArrayLike, second: ArrayLike) -> TwoWayResiduals:
    """Residuals of y (n,) after its additive main effects of two factors.

    Args:
        y: (n,) finite outcome values.
        first, second: (n,) integer level codes of the two factors.

    Returns:
        A frozen `TwoWayResiduals`; the fit is y ~ 1 + C(first) + C(second) by
        least squares (`numpy.linalg.lstsq`, treatment coding), so its
        residuals are statsmodels' ``ols("y ~ C(a) + C(b)")`` residuals.
    """
    values = as_float_vector(y, "y")
    n = values.shape[0]
    a = as_level_codes(first, "first", n=n)
    b = as_level_codes(second, "second", n=n)
    design = np.column_stack([np.ones(n), _dummies(a), _dummies(b)])
    coefficients, _, rank, _ = np.linalg.lstsq(design, values, rcond=None)
    fitted = design @ coefficients
    residuals = values - fitted
    total = float(np.sum((values - values.mean()) ** 2))
    r_squared = 1.0 - float(np.sum(residuals**2)) / total if total > 0 else 0.0
    return TwoWayResiduals(
        residuals=read_only(np.asarray(residuals, dtype=np.float64)),
        fitted=read_only(np.asarray(fitted, dtype=np.float64)),
        n_parameters=int(rank),
        r_squared=r_squared,
    )


def _dummies(codes: IntArray) -> FloatArray:
    """(n, L - 1) treatment-coded indicators (level 0 is the reference)."""
    levels = int(codes.max()) + 1
    return (codes[:, np.newaxis] == np.arange(1, levels)[np.newaxis, :]).astype(np.float64)
