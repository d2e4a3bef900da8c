"""Predictors: ridge's closed-form LOO against refitting, held-out honesty, orientation, folds."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.linear_model import Ridge
from sklearn.neighbors import KNeighborsRegressor

from gate_service.claims.predictors import (
    RIDGE_ALPHA,
    cross_validated,
    orientation_only,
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


def _group_level(n_groups: int = 6, size: int = 7, p: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Features shared by every unit of a group (a target's), outcomes that vary within it."""
    rng = np.random.default_rng(11)
    groups = np.repeat(np.arange(n_groups), size)
    features = rng.normal(size=(n_groups, p))[groups]
    y = features[:, 0] + rng.normal(size=groups.shape[0])
    return features, y


HONEST = [
    ("ridge", 3, "unit"),  # the closed form
    ("ridge", 3, "group"),
    ("knn", 3, "unit"),
    ("random_forest", 3, "group"),
    ("ridge", 1, "unit"),  # orientation only: one feature under ridge
    ("knn", 1, "unit"),  # a two-valued feature below
]


@pytest.mark.parametrize(("model", "p", "cv"), HONEST)
def test_a_units_own_outcome_never_enters_its_prediction(model: str, p: int, cv: str) -> None:
    features, y = _group_level(p=p)
    if model == "knn" and p == 1:
        features = (features > np.median(features)).astype(float)
    folds = np.arange(len(y)) if cv == "unit" else np.repeat(np.arange(6), 7) % 3
    before = cross_validated(model, features, y, folds, 0)
    for i in (0, 9, 23, 41):
        moved = y.copy()
        moved[i] += 25.0  # anything of unit i's own outcome in its prediction would show
        assert cross_validated(model, features, moved, folds, 0)[i] == pytest.approx(
            before[i], abs=1e-9
        )


def test_group_level_feature_gets_two_valued_predictions() -> None:
    bit = np.array([[1.0]] * 6 + [[0.0]] * 6)
    y = np.array([3.0, 2.0, 4.0, 3.5, 2.5, 3.0, 1.0, 0.5, 1.5, 1.0, 0.0, 2.0])
    predictions = cross_validated("ridge", bit, y, np.arange(12), 0)
    assert len(set(np.round(predictions, 12).tolist())) == 2
    assert predictions[0] > predictions[-1]
    # the bit itself, oriented: its standardised values
    assert predictions.tolist() == [1.0] * 6 + [-1.0] * 6


def test_pooled_out_of_fold_predictions_of_a_bit_would_order_a_class_by_minus_y() -> None:
    # why `oriented`: ridge's own leave-one-out predictions of the bit differ within a
    # class only by -(y_i - mean) / (n_g - 1), which anti-orders each class by outcome
    bit = standardise(np.array([[1.0]] * 6 + [[0.0]] * 6))
    y = np.array([3.0, 2.0, 4.0, 3.5, 2.5, 3.0, 1.0, 0.5, 1.5, 1.0, 0.0, 2.0])
    pooled = ridge_loo(bit, y)
    assert pooled is not None
    arms = slice(0, 6)
    assert np.all(np.argsort(pooled[arms]) == np.argsort(-y[arms], kind="stable"))


def test_orientation_flips_with_the_association_and_only_one_feature_qualifies() -> None:
    bit = np.array([[1.0]] * 6 + [[0.0]] * 6)
    y = np.array([3.0, 2.0, 4.0, 3.5, 2.5, 3.0, 1.0, 0.5, 1.5, 1.0, 0.0, 2.0])
    assert cross_validated("gradient_boosting", bit, -y, np.arange(12), 0).tolist() == (
        [-1.0] * 6 + [1.0] * 6
    )
    x, _ = _data()
    assert orientation_only("ridge", x[:, :1]) and orientation_only("knn", bit)
    assert not orientation_only("knn", x[:, :1]) and not orientation_only("ridge", x)


def test_standardise_zeroes_constant_columns() -> None:
    out = standardise(np.array([[1.0, 5.0], [3.0, 5.0]]))
    assert out.tolist() == [[-1.0, 0.0], [1.0, 0.0]]


@pytest.mark.parametrize("model", ["random_forest", "gradient_boosting"])
def test_random_models_are_seeded(model: str) -> None:
    x, y = _data(12)
    folds = np.arange(12) % 3
    first = cross_validated(model, x, y, folds, 5)
    assert np.array_equal(first, cross_validated(model, x, y, folds, 5))
