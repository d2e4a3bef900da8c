"""scikit-learn's random forest and gradient boosting, fitted without the per-tree overhead.

`beats_baseline` fits its tree models once per cross-validation fold: leave-one-unit-out
on 29 bodies is 29 forests of 100 trees for the claim and as many again for each
baseline that uses the same model. On data this small, building a tree takes
microseconds in scikit-learn's Cython builder, but each `RandomForestRegressor.fit` /
`GradientBoostingRegressor.fit` spends about 2 ms per tree in Python around it
(parameter validation, `clone` and `get_params` through `inspect.signature`, input
checks per tree, joblib dispatch): a paper claim with a forest took 10-14 s, all of it
overhead.

`forest_predictions` and `boosting_predictions` run the same algorithm as those two
estimators at the settings `predictors` uses (the defaults, ``n_estimators = 100``,
``random_state = seed``), through the same Cython tree builder, splitter, criterion
and the same random draws, in the same order, so their predictions equal the
estimators' bit for bit (``tests/claims/test_trees.py`` checks this against the public
estimators on varied data, ties and binary features included). They are used only under
the scikit-learn versions they were checked with (`CHECKED_VERSIONS`). They skip only checks whose outcome is known here:
the inputs are finite float arrays of matching shapes, standardised by `predictors`.

Only ``sklearn.tree``'s modules are imported, not ``sklearn.ensemble`` (whose import
alone costs an evaluation worker about a second). Under another scikit-learn version, or
where the private modules are not importable, `available` is False and `predictors`
uses the public estimators instead (slower, same numbers).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np

from .frame import FloatArray

#: scikit-learn versions (major, minor) whose estimators these paths were checked
#: against (tests/claims/test_trees.py); under any other, `predictors` uses the public
#: estimators. Before 1.9 gradient boosting's stage trees used the Friedman MSE
#: criterion, so its fast path would not equal them; a new version is added here once
#: the tests pass under it.
CHECKED_VERSIONS = ((1, 9),)

try:  # scikit-learn's tree internals
    import sklearn
    from sklearn.tree._criterion import MSE
    from sklearn.tree._splitter import BestSplitter
    from sklearn.tree._tree import DepthFirstTreeBuilder, Tree

    _version = tuple(int(part) for part in sklearn.__version__.split(".")[:2])
    available = _version in CHECKED_VERSIONS
except (ImportError, ValueError):  # pragma: no cover - the public estimators instead
    available = False

#: `RandomForestRegressor` and `GradientBoostingRegressor` draw each tree's seed below this.
_MAX_INT = int(np.iinfo(np.int32).max)
#: The splitter's seed is ``random_state.randint(0, RAND_R_MAX)`` (``tree/_utils.pxd``).
_RAND_R_MAX = 2147483647
#: `max_depth = None`: the builder's "no limit".
_NO_DEPTH_LIMIT = _MAX_INT
#: `GradientBoostingRegressor` defaults.
BOOSTING_STAGES = 100
BOOSTING_DEPTH = 3
BOOSTING_RATE = 0.1


def _build(
    x: np.ndarray, y: np.ndarray, weight: FloatArray, random_state: Any, max_depth: int
) -> Any:
    """One `DecisionTreeRegressor` tree (squared error, best splitter, every feature,
    min_samples_split 2, min_samples_leaf 1, no weight fraction, no impurity threshold,
    no leaf limit, no pruning), built as its ``_fit`` builds it. `x` (n, p) float32
    (Fortran order saves the builder a copy), `y` (n, 1) C-contiguous float64, `weight`
    (n,) float64; `random_state` a ``numpy.random.RandomState`` (the splitter draws one
    integer from it)."""
    n, p = x.shape
    criterion = MSE(1, n)
    splitter = BestSplitter(criterion, p, 1, 0.0, random_state, None)
    tree = Tree(p, np.ones(1, dtype=np.intp), 1)
    DepthFirstTreeBuilder(splitter, 2, 1, 0.0, max_depth, 0.0).build(tree, x, y, weight, None)
    return tree


class _Drawn:
    """A random state whose one draw is known: what a splitter reads of a fresh
    ``RandomState(tree seed)`` (its ``randint(0, RAND_R_MAX)``, the splitter's seed),
    without making that state again for every fold (a ``RandomState`` costs more to
    seed than a small tree costs to build)."""

    __slots__ = ("value",)

    def __init__(self, value: int) -> None:
        self.value = value

    def randint(self, low: int, high: int) -> int:
        return self.value


@lru_cache(maxsize=64)
def _forest_draws(seed: int, n: int, n_trees: int) -> tuple[tuple[_Drawn, FloatArray], ...]:
    """(splitter seed, bootstrap counts as float weights (n,)) of each tree of
    ``RandomForestRegressor(random_state=seed)`` on n samples: `_set_random_states`
    draws one seed per tree from ``RandomState(seed)``; `_generate_sample_indices`
    draws n indices from a fresh ``RandomState(tree seed)``, and the tree's own fit
    gives its splitter another fresh one. The same for every fold of one size."""
    state = np.random.RandomState(seed)
    seeds = [int(state.randint(_MAX_INT)) for _ in range(n_trees)]
    out = []
    for tree_seed in seeds:
        indices = np.random.RandomState(tree_seed).randint(0, n, n).astype(np.int32)
        weight = np.bincount(indices, minlength=n).astype(np.float64)
        weight.setflags(write=False)
        splitter_seed = int(np.random.RandomState(tree_seed).randint(0, _RAND_R_MAX))
        out.append((_Drawn(splitter_seed), weight))
    return tuple(out)


def forest_predictions(
    x_train: FloatArray, y_train: FloatArray, x_test: FloatArray, seed: int, n_trees: int
) -> FloatArray:
    """``RandomForestRegressor(n_estimators=n_trees, random_state=seed, n_jobs=1)
    .fit(x_train, y_train).predict(x_test)``, bit for bit."""
    x = np.asfortranarray(x_train, dtype=np.float32)
    y = np.ascontiguousarray(np.asarray(y_train, dtype=np.float64).reshape(-1, 1))
    test = np.ascontiguousarray(x_test, dtype=np.float32)
    out = np.zeros(test.shape[0], dtype=np.float64)
    for drawn, weight in _forest_draws(seed, x.shape[0], n_trees):
        tree = _build(x, y, weight, drawn, _NO_DEPTH_LIMIT)
        out += tree.predict(test)[:, 0]
    out /= n_trees
    return out


def _initial(constant: np.ndarray, n: int) -> np.ndarray:
    """(n, 1) raw predictions of the initial estimator: DummyRegressor's ``predict``
    (``np.full``, raveled), as float64, through the identity link."""
    flat = np.full((n, 1), constant, dtype=constant.dtype).ravel()
    return np.asarray(flat.astype(np.float64).reshape(-1, 1))


def boosting_predictions(
    x_train: FloatArray, y_train: FloatArray, x_test: FloatArray, seed: int
) -> FloatArray:
    """``GradientBoostingRegressor(random_state=seed).fit(x_train, y_train)
    .predict(x_test)``, bit for bit: squared error, the mean as the initial
    prediction, 100 stages of depth-3 trees on the negative gradient with unit sample
    weights, learning rate 0.1, every feature, no subsampling; the stage trees' splitters
    draw in turn from one ``RandomState(seed)``."""
    x_c = np.ascontiguousarray(x_train, dtype=np.float32)
    x = np.asfortranarray(x_c)
    y = np.asarray(y_train, dtype=np.float64)
    n = x.shape[0]
    weight = np.ones(n, dtype=np.float64)
    # DummyRegressor(strategy="mean") on y as a column, its predictions as float64
    constant = np.reshape(np.average(np.reshape(y, (-1, 1)), axis=0), (1, -1))
    raw = _initial(constant, n)
    rng = np.random.RandomState(seed)
    stages = []
    for _ in range(BOOSTING_STAGES):
        # HalfSquaredError: gradient = raw - y; the tree is fitted on its negative
        gradient = -(raw[:, 0] - y)
        target = np.ascontiguousarray(gradient.reshape(-1, 1))
        tree = _build(x, target, weight, rng, BOOSTING_DEPTH)
        # the squared-error leaves need no line search: raw += rate * leaf value
        leaves = tree.apply(x_c)
        raw[:, 0] += BOOSTING_RATE * tree.value[:, 0, 0].take(leaves, axis=0)
        stages.append(tree)
    # `predict_stages`: stage by stage, out += rate * leaf value (as in the fit above)
    test = np.ascontiguousarray(x_test, dtype=np.float32)
    out = _initial(constant, test.shape[0])[:, 0]
    for tree in stages:
        out += BOOSTING_RATE * tree.predict(test)[:, 0]
    return np.asarray(out, dtype=np.float64)
