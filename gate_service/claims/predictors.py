"""Predictors of `beats_baseline`: feature matrices, models, and their cross-validation.

Choices:
- Features are standardised once over all units (z-scores; a constant column
  becomes 0). This is unsupervised (it never sees the outcome), so the
  cross-validation stays honest, and it makes ridge's closed form exact.
- Models (scikit-learn): ridge (alpha = 1), kNN (k = min(5, n_train)),
  random forest (100 trees, n_jobs = 1), gradient boosting (defaults); every
  random model gets ``random_state = spec.seed``.
- Cross-validation: `leave_one_unit_out`, or `{leave_one_group_out: key}`
  (all units of one level of `key` held out together). Ridge under
  leave-one-unit-out uses the exact closed form
  yhat_(-i) = (yhat_i - h_ii y_i) / (1 - h_ii) with an unpenalised intercept,
  equal to refitting sklearn's Ridge n times.
- A held-out unit's own outcome never enters its own prediction: each
  prediction is the fitted model of the other folds, used as it is. (An
  earlier version averaged the out-of-fold predictions over units with
  identical features; that puts every tied unit's outcome back into its
  neighbours' predictions and, through them, its own: on pure-noise pair
  data the target prior then reached Spearman +0.35.) The price of honesty:
  under leave-one-unit-out a group-level feature (the target's features, the
  class bit, the target's scratch success, shared by all pairs of a target)
  predicts each unit from the other members of its group, so its
  predictions vary within the group by about -(y_i - mean_g) / (n_g - 1), a
  small artefact anti-correlated with y (a Spearman of about -0.1 on 6 x 7
  noise pairs). It weakens such a baseline a little; leave-one-group-out on
  the group's key (`BeatsBaselineClaim.baseline_cv`) has no such artefact
  but asks a different question (see docs/claims.md).
- Each model is fitted once per fold; the resulting out-of-fold predictions
  are then held fixed while the evaluation is bootstrapped.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from schemas.claims import CovariatePredictor, LeaveOneGroupOut, ModelPredictor

from .base import ClaimData, ClaimRefused, Inconclusive
from .frame import FloatArray, Frame, IntArray

RIDGE_ALPHA = 1.0
KNN_NEIGHBOURS = 5
FOREST_TREES = 100


def _entity(data: ClaimData, key: str, name: str) -> Mapping[str, Any]:
    kind = data.experiment.entities.get(key)
    if kind is None:
        raise ClaimRefused(f"predictor.features: unit key {key!r} is not mapped to an entity kind")
    attributes = data.entities.get(kind, {}).get(name)
    if attributes is None:
        raise ClaimRefused(f"entities.{kind}.{name}: unknown entity (named by unit key {key!r})")
    return attributes


def _entity_features(data: ClaimData, key: str, name: str) -> dict[str, float]:
    attributes = _entity(data, key, name)
    features = attributes.get("features")
    kind = data.experiment.entities[key]
    if not isinstance(features, Mapping) or not features:
        raise ClaimRefused(f"entities.{kind}.{name}: no 'features' attribute")
    out: dict[str, float] = {}
    for feature, value in features.items():
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ClaimRefused(
                f"entities.{kind}.{name}.features.{feature}: {value!r} is not a number"
            ) from None
        if not math.isfinite(number):
            raise ClaimRefused(f"entities.{kind}.{name}.features.{feature}: not finite")
        out[str(feature)] = number
    return out


def entity_matrix(frame: Frame, data: ClaimData, key: str) -> tuple[FloatArray, list[str]]:
    """(n, p) features of the entity each unit names under `key`, with the feature names."""
    names = frame.values(key)
    cache = {name: _entity_features(data, key, name) for name in sorted(set(names))}
    feature_names = sorted(next(iter(cache.values())))
    for name, features in cache.items():
        if sorted(features) != feature_names:
            kind = data.experiment.entities[key]
            missing = sorted(set(feature_names) ^ set(features))
            raise ClaimRefused(
                f"entities.{kind}.{name}.features: feature names differ from the other "
                f"entities' ({missing})"
            )
    matrix = np.array([[cache[n][f] for f in feature_names] for n in names], dtype=np.float64)
    return matrix, [f"{key}.{f}" for f in feature_names]


def _column(frame: Frame, data: ClaimData, name: str) -> tuple[FloatArray, list[str]]:
    if "." in name and name.split(".", 1)[0] in data.experiment.entities:
        key, feature = name.split(".", 1)
        matrix, names = entity_matrix(frame, data, key)
        if name not in names:
            raise ClaimRefused(f"predictor.features: entities have no feature {feature!r}")
        return matrix[:, [names.index(name)]], [name]
    if data.experiment.covariates.get(name) == "category":
        values = frame.keys(name)
        levels = sorted(set(values))
        onehot = np.array([[v == level for level in levels] for v in values], dtype=np.float64)
        return onehot, [f"{name}={level}" for level in levels]
    return frame.numeric(name)[:, np.newaxis], [name]


def claim_matrix(
    features: str | tuple[str, ...],
    frame: Frame,
    data: ClaimData,
    *,
    source: str | None,
    target: str | None,
) -> tuple[FloatArray, list[str]]:
    """The (n, p) feature matrix of a model predictor's `features`."""
    if features == "pair_difference":
        assert source is not None and target is not None
        t, names = entity_matrix(frame, data, target)
        s, _ = entity_matrix(frame, data, source)
        return t - s, [n.split(".", 1)[1] + "_difference" for n in names]
    if features == "target":
        assert target is not None
        return entity_matrix(frame, data, target)
    if features == "source":
        assert source is not None
        return entity_matrix(frame, data, source)
    assert isinstance(features, tuple)
    parts = [_column(frame, data, name) for name in features]
    return np.hstack([p[0] for p in parts]), [n for p in parts for n in p[1]]


def standardise(matrix: FloatArray) -> FloatArray:
    """Column z-scores over all units; constant columns become 0."""
    mean = matrix.mean(axis=0)
    sd = matrix.std(axis=0)
    safe = np.where(sd > 0, sd, 1.0)
    return np.where(sd > 0, (matrix - mean) / safe, 0.0)


def folds(cv: str | LeaveOneGroupOut, frame: Frame) -> IntArray:
    """Fold id per unit: each unit its own fold, or one fold per level of the group key."""
    if isinstance(cv, LeaveOneGroupOut):
        ids = frame.codes(cv.leave_one_group_out)
        if int(ids.max()) + 1 < 2:
            raise Inconclusive(
                f"1 level of {cv.leave_one_group_out!r}: leave-one-group-out needs at least 2"
            )
        return ids
    return np.arange(frame.n, dtype=np.int64)


def _model(name: str, seed: int, n_train: int) -> Any:
    if name == "ridge":
        from sklearn.linear_model import Ridge

        return Ridge(alpha=RIDGE_ALPHA)
    if name == "knn":
        from sklearn.neighbors import KNeighborsRegressor

        return KNeighborsRegressor(n_neighbors=max(1, min(KNN_NEIGHBOURS, n_train)))
    if name == "random_forest":
        from sklearn.ensemble import RandomForestRegressor

        return RandomForestRegressor(n_estimators=FOREST_TREES, random_state=seed, n_jobs=1)
    if name == "gradient_boosting":
        from sklearn.ensemble import GradientBoostingRegressor

        return GradientBoostingRegressor(random_state=seed)
    raise ClaimRefused(f"predictor.model: unknown model {name!r}")


def fit_predict(
    name: str, seed: int, x_train: FloatArray, y_train: FloatArray, x_test: FloatArray
) -> FloatArray:
    """`name`'s model (`_model`) fitted on (x_train, y_train), its predictions at x_test.

    The tree ensembles go through `trees`, which builds the same trees as the
    scikit-learn estimators without their per-tree overhead (identical predictions,
    several times faster on the gate's small unit tables)."""
    from . import trees

    if trees.available and name == "random_forest":
        return trees.forest_predictions(x_train, y_train, x_test, seed, FOREST_TREES)
    if trees.available and name == "gradient_boosting":
        return trees.boosting_predictions(x_train, y_train, x_test, seed)
    fitted = _model(name, seed, x_train.shape[0]).fit(x_train, y_train)
    return np.asarray(fitted.predict(x_test), dtype=np.float64)


def ridge_loo(matrix: FloatArray, y: FloatArray, alpha: float = RIDGE_ALPHA) -> FloatArray | None:
    """Exact leave-one-out predictions of ridge with an unpenalised intercept; None if unstable."""
    n, p = matrix.shape
    design = np.column_stack([np.ones(n), matrix])
    penalty = np.eye(p + 1) * alpha
    penalty[0, 0] = 0.0
    gram = design.T @ design + penalty
    try:
        solved = np.linalg.solve(gram, design.T)  # (p + 1, n)
    except np.linalg.LinAlgError:
        return None
    fitted = design @ (solved @ y)
    leverage = np.einsum("ij,ji->i", design, solved)
    if np.any(1.0 - leverage < 1e-10):
        return None
    return np.asarray((fitted - leverage * y) / (1.0 - leverage), dtype=np.float64)


def cross_validated(
    model: str, matrix: FloatArray, y: FloatArray, fold_ids: IntArray, seed: int
) -> FloatArray:
    """Out-of-fold predictions (n,) of `model` on the standardised features `matrix` (n, p).

    Unit i's prediction comes from the model fitted on the units outside its
    fold (`fold_ids`, (n,)) only, so y_i never enters it: the model's own
    prediction, or, where the model can express nothing but an orientation
    (`orientation_only`), the feature times that orientation (`oriented`).
    """
    if orientation_only(model, matrix):
        return oriented(model, matrix, y, fold_ids, seed)
    return out_of_fold(model, matrix, y, fold_ids, seed)


def orientation_only(model: str, matrix: FloatArray) -> bool:
    """Whether `model` on `matrix` (n, p) can only order the units one way or the other.

    True for a single feature with at most two distinct values (any model of
    it predicts one value per side) and for ridge on a single feature (an
    affine map of it).
    """
    if matrix.shape[1] != 1:
        return False
    return model == "ridge" or np.unique(matrix[:, 0]).shape[0] <= 2


def oriented(
    model: str, matrix: FloatArray, y: FloatArray, fold_ids: IntArray, seed: int
) -> FloatArray:
    """The standardised feature (n,) times the sign `model` gives it outside each unit's fold.

    For a model that can only orient its one feature (`orientation_only`),
    its out-of-fold predictions are the feature under fold-specific affine
    maps; those maps differ between folds only through the held-out units'
    outcomes, and across units sharing a feature value they order the units
    by minus their outcomes (about -(y_i - mean) / (n_g - 1) each): an
    artefact, not information. The orientation learned without unit i,
    applied to the feature itself, keeps all the model can express and
    drops the artefact; y_i still never enters unit i's prediction. The sign
    is sign(f(max) - f(min)) of the fitted model f (for ridge, the sign of
    the training fold's covariance, which the penalty does not change); 0
    where the model is flat.
    """
    z = standardise(matrix)
    column = z[:, 0]
    n_folds = int(fold_ids.max()) + 1
    sizes = np.bincount(fold_ids, minlength=n_folds)
    _check_training(int(column.shape[0] - sizes.max()))
    if model == "ridge":
        slopes = _training_covariances(column, y, fold_ids, n_folds)
    else:
        ends = np.array([[column.min()], [column.max()]])
        slopes = np.empty(n_folds, dtype=np.float64)
        for fold in range(n_folds):
            train = fold_ids != fold
            low, high = fit_predict(model, seed, z[train], y[train], ends)
            slopes[fold] = high - low
    return np.asarray(np.sign(slopes)[fold_ids] * column, dtype=np.float64)


def _training_covariances(
    x: FloatArray, y: FloatArray, fold_ids: IntArray, n_folds: int
) -> FloatArray:
    """(folds,) sum over each fold's training units of (x - mean)(y - mean), by downdating."""
    n = x.shape[0]
    count = n - np.bincount(fold_ids, minlength=n_folds)
    sum_x = x.sum() - np.bincount(fold_ids, weights=x, minlength=n_folds)
    sum_y = y.sum() - np.bincount(fold_ids, weights=y, minlength=n_folds)
    sum_xy = np.dot(x, y) - np.bincount(fold_ids, weights=x * y, minlength=n_folds)
    return np.asarray(sum_xy - sum_x * sum_y / count, dtype=np.float64)


def _check_training(n_train: int) -> None:
    if n_train < 2:
        raise Inconclusive(
            f"a cross-validation fold leaves {n_train} training unit(s); it needs at least 2"
        )


def out_of_fold(
    model: str, matrix: FloatArray, y: FloatArray, fold_ids: IntArray, seed: int
) -> FloatArray:
    x = standardise(matrix)
    n = y.shape[0]
    n_folds = int(fold_ids.max()) + 1
    if model == "ridge" and n_folds == n:
        closed = ridge_loo(x, y)
        if closed is not None:
            return closed
    out = np.empty(n, dtype=np.float64)
    for fold in range(n_folds):
        test = fold_ids == fold
        train = ~test
        n_train = int(np.count_nonzero(train))
        _check_training(n_train)
        out[test] = fit_predict(model, seed, x[train], y[train], x[test])
    return out


def covariate_predictions(predictor: CovariatePredictor, frame: Frame) -> FloatArray:
    return float(predictor.sign) * frame.numeric(predictor.covariate)


def model_predictions(
    predictor: ModelPredictor,
    frame: Frame,
    data: ClaimData,
    y: FloatArray,
    seed: int,
    *,
    source: str | None,
    target: str | None,
) -> FloatArray:
    matrix, _ = claim_matrix(predictor.features, frame, data, source=source, target=target)
    return cross_validated(predictor.model, matrix, y, folds(predictor.cv, frame), seed)
