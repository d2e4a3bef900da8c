"""Predictors: ridge's closed-form LOO against refitting, the tie rule, folds."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.linear_model import Ridge
from sklearn.neighbors import KNeighborsRegressor

from gate_service.claims.predictors import (
    RIDGE_ALPHA,
    average_ties,
    cross_validated,
    ridge_loo,
    standardise,
)


def _data(n: int = 25, p: int = 3) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(7)
    x = rng.normal(size=(n, p)) * [1.0, 3.0, 0.5] + [0.0, 10.0, -2.0]
    return x, x @ [1.0, 0.2, -0.5] + rng.normal(size=n)


def test_ridge_closed_form_equals_refitting_sklearn() -> None:
    x, y = _data()
    z = standardise(x)
    refit = [
        Ridge(alpha=RIDGE_ALPHA).fit(np.delete(z, i, 0), np.delete(y, i)).predict(z[i : i + 1])[0]
        for i in range(len(y))
    ]
    closed = ridge_loo(z, y)
    assert closed is not None
    assert np.allclose(closed, refit, atol=1e-12)
    folds = np.arange(len(y))
    assert np.allclose(cross_validated("ridge", x, y, folds, 0), refit, atol=1e-12)


def test_knn_leave_one_group_out_refits_per_group() -> None:
    x, y = _data()
    folds = np.arange(len(y)) % 5
    z = standardise(x)
    expected = np.empty(len(y))
    for fold in range(5):
        test = folds == fold
        model = KNeighborsRegressor(n_neighbors=5).fit(z[~test], y[~test])
        expected[test] = model.predict(z[test])
    assert np.allclose(cross_validated("knn", x, y, folds, 0), expected)


def test_ties_share_one_prediction() -> None:
    matrix = np.array([[0.0], [1.0], [0.0], [1.0], [2.0]])
    predictions = np.array([1.0, 2.0, 3.0, 6.0, 5.0])
    assert average_ties(predictions, matrix).tolist() == [2.0, 4.0, 2.0, 4.0, 5.0]


def test_group_level_feature_gets_two_valued_predictions() -> None:
    bit = np.array([[1.0]] * 6 + [[0.0]] * 6)
    y = np.array([3.0, 2.0, 4.0, 3.5, 2.5, 3.0, 1.0, 0.5, 1.5, 1.0, 0.0, 2.0])
    predictions = cross_validated("ridge", bit, y, np.arange(12), 0)
    assert len(set(np.round(predictions, 12).tolist())) == 2
    assert predictions[0] > predictions[-1]


def test_standardise_zeroes_constant_columns() -> None:
    out = standardise(np.array([[1.0, 5.0], [3.0, 5.0]]))
    assert out.tolist() == [[-1.0, 0.0], [1.0, 0.0]]


@pytest.mark.parametrize("model", ["random_forest", "gradient_boosting"])
def test_random_models_are_seeded(model: str) -> None:
    x, y = _data(12)
    folds = np.arange(12) % 3
    first = cross_validated(model, x, y, folds, 5)
    assert np.array_equal(first, cross_validated(model, x, y, folds, 5))
