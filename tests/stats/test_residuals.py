"""Two-way additive residuals: hand-computed grids and statsmodels' OLS on incomplete designs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import statsmodels.formula.api as smf

from gate_service.stats import two_way_residuals


def test_complete_grid_is_double_centring() -> None:
    # 2 x 3 grid: rows means 2 and 5, column means 2.5, 3.5, 4.5, grand mean 3.5
    y = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    y[0, 0] = 0.0  # break additivity: row 0 mean 5/3, column 0 mean 2, grand 20/6
    rows, columns = np.meshgrid(np.arange(2), np.arange(3), indexing="ij")
    fit = two_way_residuals(y.ravel(), rows.ravel(), columns.ravel())
    expected = y - y.mean(axis=1, keepdims=True) - y.mean(axis=0, keepdims=True) + y.mean()
    np.testing.assert_allclose(fit.residuals, expected.ravel(), atol=1e-12)
    # by hand: cell (0, 0) is 0 - 5/3 - 2 + 20/6 = -1/3
    assert fit.residuals[0] == pytest.approx(-1.0 / 3.0)
    assert fit.n_parameters == 1 + 1 + 2


def test_additive_outcome_has_no_residual() -> None:
    rows, columns = np.meshgrid(np.arange(4), np.arange(5), indexing="ij")
    keep = rows.ravel() != columns.ravel()  # incomplete: no diagonal
    y = (2.0 * rows + 0.5 * columns**2).ravel()[keep]
    fit = two_way_residuals(y, rows.ravel()[keep], columns.ravel()[keep])
    np.testing.assert_allclose(fit.residuals, 0.0, atol=1e-10)
    assert fit.r_squared == pytest.approx(1.0)


@pytest.mark.parametrize("seed", [0, 1])
def test_ordered_pairs_without_diagonal_match_statsmodels(seed: int) -> None:
    # the 812-pair design in small: 9 bodies, all ordered pairs of distinct bodies
    rng = np.random.default_rng(seed)
    pairs = [(t, s) for t in range(9) for s in range(9) if t != s]
    target = np.array([t for t, _ in pairs])
    source = np.array([s for _, s in pairs])
    y = rng.normal(size=9)[target] + rng.normal(size=9)[source] + rng.normal(size=len(pairs))
    fit = two_way_residuals(y, target, source)
    frame = pd.DataFrame({"y": y, "t": target, "s": source})
    ols = smf.ols("y ~ C(t) + C(s)", data=frame).fit()
    np.testing.assert_allclose(fit.residuals, ols.resid.to_numpy(), atol=1e-10)
    assert fit.r_squared == pytest.approx(ols.rsquared)
    assert fit.n_parameters == 17
    # and it is not the naive double centring, which is only right on complete grids
    means_t = np.bincount(target, weights=y) / np.bincount(target)
    means_s = np.bincount(source, weights=y) / np.bincount(source)
    naive = y - means_t[target] - means_s[source] + y.mean()
    assert not np.allclose(naive, fit.residuals, atol=1e-3)


def test_ragged_design_matches_statsmodels() -> None:
    rng = np.random.default_rng(7)
    first = rng.integers(0, 5, size=40)
    second = rng.integers(0, 6, size=40)
    y = rng.normal(size=40)
    fit = two_way_residuals(y, first, second)
    frame = pd.DataFrame({"y": y, "a": first, "b": second})
    ols = smf.ols("y ~ C(a) + C(b)", data=frame).fit()
    np.testing.assert_allclose(fit.residuals, ols.resid.to_numpy(), atol=1e-10)


def test_errors_name_the_parameter() -> None:
    with pytest.raises(ValueError, match="second must have length 3"):
        two_way_residuals([1.0, 2.0, 3.0], [0, 1, 1], [0, 1])
    with pytest.raises(ValueError, match="y must contain only finite values"):
        two_way_residuals([1.0, np.nan], [0, 1], [0, 1])
