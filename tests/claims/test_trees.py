"""claims.trees: the forest and boosting fast paths equal scikit-learn's estimators bit for bit.

Verdicts must not change with the speed-up (same data, spec and seed give the same
verdict bytes), so every comparison is exact (`np.array_equal`), never approximate, on
data shaped like the gate's (a few to a few dozen units, 1-13 standardised features) and
on the cases where the builder's tie-breaking and random draws matter: tied and binary
features, a constant column, tied outcomes, one feature, two samples.
"""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.ensemble import GradientBoostingRegressor, RandomForestRegressor

from gate_service.claims import trees
from gate_service.claims.predictors import FOREST_TREES, cross_validated, fit_predict

# (n, p, what, seed): each case's data come from `_case`; the seed is the model's too
CASES = [
    (29, 13, "continuous", 0),
    (28, 13, "rounded", 3),  # many ties in every feature
    (12, 3, "binary", 1),  # a 0/1 first feature, as the class bit
    (20, 4, "constant", 0),  # a constant column
    (15, 1, "tied_outcome", 2),
    (2, 2, "continuous", 0),
    (37, 6, "continuous", 4),
]


def _case(n: int, p: int, what: str, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(1000 * n + 10 * p + seed)
    x = rng.normal(size=(n, p))
    y = x[:, 0] * 0.5 + rng.normal(size=n)
    if what == "rounded":
        x = np.round(x)
    if what == "binary":
        x[:, 0] = rng.integers(0, 2, n)
    if what == "constant":
        x[:, 1] = 3.0
    if what == "tied_outcome":
        y = np.round(y)
    test = np.vstack([x[:3], rng.normal(size=(4, p)), [x.min(axis=0)], [x.max(axis=0)]])
    return x, y, test


def test_the_fast_paths_are_in_use() -> None:
    # otherwise `predictors` runs the public estimators (slower, same numbers): under a
    # new scikit-learn, run these tests and add its version to CHECKED_VERSIONS
    assert trees.available


@pytest.mark.parametrize("n,p,what,seed", CASES)
def test_forest_equals_random_forest_regressor(n: int, p: int, what: str, seed: int) -> None:
    x, y, test = _case(n, p, what, seed)
    expected = (
        RandomForestRegressor(n_estimators=FOREST_TREES, random_state=seed, n_jobs=1)
        .fit(x, y)
        .predict(test)
    )
    got = trees.forest_predictions(x, y, test, seed, FOREST_TREES)
    assert got.dtype == np.float64
    assert np.array_equal(got, expected)


@pytest.mark.parametrize("n,p,what,seed", CASES)
def test_boosting_equals_gradient_boosting_regressor(n: int, p: int, what: str, seed: int) -> None:
    x, y, test = _case(n, p, what, seed)
    expected = GradientBoostingRegressor(random_state=seed).fit(x, y).predict(test)
    got = trees.boosting_predictions(x, y, test, seed)
    assert got.dtype == np.float64
    assert np.array_equal(got, expected)


def test_forest_draws_are_shared_by_folds_of_one_size_only() -> None:
    # the cache is keyed by (seed, n, trees): folds of another size draw afresh
    a = trees._forest_draws(0, 10, 5)
    assert trees._forest_draws(0, 10, 5) is a
    b = trees._forest_draws(0, 11, 5)
    assert [w.shape for _, w in b] == [(11,)] * 5
    assert all(float(w.sum()) == 11.0 for _, w in b)


@pytest.mark.parametrize("model", ["random_forest", "gradient_boosting"])
def test_cross_validation_equals_refitting_the_estimators(model: str) -> None:
    # leave-one-unit-out through `predictors`, as a claim runs it, against the public
    # estimators refitted per fold (the predictions the verdicts were made of before)
    x, y, _ = _case(6, 3, "rounded", 1)
    folds = np.arange(len(y))
    z = (x - x.mean(axis=0)) / x.std(axis=0)
    expected = np.empty(len(y))
    for i in range(len(y)):
        train = folds != i
        estimator = (
            RandomForestRegressor(n_estimators=FOREST_TREES, random_state=2, n_jobs=1)
            if model == "random_forest"
            else GradientBoostingRegressor(random_state=2)
        )
        expected[i] = estimator.fit(z[train], y[train]).predict(z[~train])[0]
    assert np.array_equal(cross_validated(model, x, y, folds, 2), expected)
    assert np.array_equal(fit_predict(model, 2, z[1:], y[1:], z[:1]), expected[:1])
