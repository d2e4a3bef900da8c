"""The permutation test of a `best_of` pass on iid units: refit, select, correlate.

Under the null that the outcome is independent of every candidate's features over
exchangeable (iid) units, permuting y leaves the data's distribution unchanged, so
the whole procedure (each candidate's cross-validated fit, the selection of the best,
its correlation with y) run on permuted y gives the null distribution of the selected
metric exactly. The test counts permutations whose best signed metric is at least the
observed one: p = (1 + count) / (1 + draws), valid at any level and number of draws,
and it accounts for the selection itself (no Bonferroni factor).

Why it is needed: a candidate's held-out predictions are honest unit by unit (y_i
never enters unit i's prediction), but their correlation with y is not a null-centred
statistic. A ridge on one feature is oriented by the training folds' covariance, which
is the full data's sign at nearly every fold, so its predictions correlate with y by
about |corr(feature, y)|: under the null it passes a one-sided test about twice as
often as it should (docs/sequential.md), and the percentile interval cannot see that.
Refitting on permuted y reproduces exactly that orientation, so the test holds.

Refits, per candidate (`permuted_predictions`):
- a ridge on one feature (`predictors.orientation_only`): the fold covariances of all
  permutations at once (vectorised downdating);
- ridge and kNN otherwise: their held-out predictions are linear in y for fixed
  features and folds (ridge's closed form and per-fold fits; kNN's neighbour means),
  so the (n, n) operator is built once from the basis vectors, checked against the
  observed predictions, and applied to every permutation;
- any other model (random forest, gradient boosting, an orientation by another model):
  a refit per permutation, capped at `REFIT_DRAWS`, so its smallest attainable p is
  1 / (1 + REFIT_DRAWS): a conservative cap, said in the record.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from .frame import FloatArray, IntArray
from .predictors import RIDGE_ALPHA, cross_validated, fit_predict, orientation_only, standardise

#: refits per permutation for models whose predictions are not linear in y
REFIT_DRAWS = 199
_LINEAR = ("ridge", "knn")
_BLOCK = 2_000
_TOLERANCE = 1e-12


@dataclass(frozen=True)
class Candidate:
    """One candidate as the test refits it: its model, standardised features (n, p) and
    fold ids (n,)."""

    model: str
    matrix: FloatArray
    fold_ids: IntArray


@dataclass(frozen=True)
class SelectionPermutation:
    """The test's result: the one-sided p of the best signed metric, the draws made, and
    whether a candidate's refits were capped at `REFIT_DRAWS`."""

    p: float
    n_permutations: int
    capped: bool
    min_attainable_p: float


def _row_correlations(predictions: FloatArray, ys: FloatArray, kind: str) -> FloatArray:
    """(B,) the metric of each row of predictions (B, n) with the same row of ys (B, n);
    NaN where a row's predictions are constant (no correlation: never the best)."""
    a = stats.rankdata(predictions, axis=1) if kind == "spearman" else predictions
    b = stats.rankdata(ys, axis=1) if kind == "spearman" else ys
    a = a - a.mean(axis=1, keepdims=True)
    b = b - b.mean(axis=1, keepdims=True)
    norm = np.sqrt((a * a).sum(axis=1) * (b * b).sum(axis=1))
    with np.errstate(invalid="ignore", divide="ignore"):
        r = (a * b).sum(axis=1) / norm
    spread = np.ptp(predictions, axis=1)
    return np.where(spread > 0.0, r, np.nan)


def _oriented_ridge(column: FloatArray, fold_ids: IntArray, ys: FloatArray) -> FloatArray:
    """(B, n) `predictors.oriented` for ridge on one standardised column, every row of ys:
    the sign of each training fold's covariance times the column."""
    n_folds = int(fold_ids.max()) + 1
    member = np.zeros((column.shape[0], n_folds))
    member[np.arange(column.shape[0]), fold_ids] = 1.0
    count = column.shape[0] - member.sum(axis=0)
    sum_x = column.sum() - column @ member  # (folds,)
    sum_y = ys.sum(axis=1, keepdims=True) - ys @ member  # (B, folds)
    sum_xy = (ys @ column)[:, None] - (ys * column) @ member
    slopes = sum_xy - sum_x * sum_y / count
    return np.asarray(np.sign(slopes)[:, fold_ids] * column, dtype=np.float64)


def _linear_operator(candidate: Candidate, seed: int) -> FloatArray:
    """(n, n) L with held-out predictions = L @ y, as `predictors.out_of_fold` makes them:
    ridge's closed form under leave-one-unit-out, else one multi-output fit per fold on
    the identity's training rows (the fold's predictions of every basis vector)."""
    x = standardise(candidate.matrix)
    n = x.shape[0]
    fold_ids = candidate.fold_ids
    n_folds = int(fold_ids.max()) + 1
    if candidate.model == "ridge" and n_folds == n:
        design = np.column_stack([np.ones(n), x])
        penalty = np.eye(x.shape[1] + 1) * RIDGE_ALPHA
        penalty[0, 0] = 0.0
        solved = np.linalg.solve(design.T @ design + penalty, design.T)
        hat = design @ solved
        leverage = np.diag(hat)
        return np.asarray((hat - np.diag(leverage)) / (1.0 - leverage)[:, None])
    identity = np.eye(n)
    operator = np.empty((n, n))
    for fold in range(n_folds):
        test = fold_ids == fold
        train = ~test
        operator[test] = fit_predict(candidate.model, seed, x[train], identity[train], x[test])
    return operator


def permuted_predictions(
    candidate: Candidate, ys: FloatArray, seed: int, operator: FloatArray | None
) -> FloatArray:
    """(B, n) the candidate's held-out predictions refitted on each row of ys (B, n).

    `operator` is the candidate's linear operator where it has one (`linear_operator`),
    else None (orientation or a refit per row)."""
    if orientation_only(candidate.model, candidate.matrix) and candidate.model == "ridge":
        return _oriented_ridge(standardise(candidate.matrix)[:, 0], candidate.fold_ids, ys)
    if operator is not None:
        return np.asarray(ys @ operator.T, dtype=np.float64)
    fitted = [
        cross_validated(candidate.model, candidate.matrix, row, candidate.fold_ids, seed)
        for row in ys
    ]
    return np.stack(fitted)


def linear_operator(
    candidate: Candidate, y: FloatArray, observed: FloatArray, seed: int
) -> FloatArray | None:
    """The candidate's (n, n) operator when its predictions are linear in y (ridge, kNN,
    not an orientation) and reproduce the observed ones; else None."""
    if candidate.model not in _LINEAR or orientation_only(candidate.model, candidate.matrix):
        return None
    try:
        operator = _linear_operator(candidate, seed)
    except (np.linalg.LinAlgError, ValueError):
        return None
    scale = max(1.0, float(np.abs(observed).max()))
    if not np.allclose(operator @ y, observed, rtol=1e-8, atol=1e-9 * scale):
        return None
    return operator


def selection_permutation_test(
    candidates: list[Candidate],
    observed: list[FloatArray],
    y: FloatArray,
    *,
    kind: str,
    sign: float,
    best: float,
    draws: int,
    rng: np.random.Generator,
    seed: int,
) -> SelectionPermutation:
    """One-sided p of the best signed metric `best` (sign x metric of the selected
    candidate) among `candidates` (each with its observed predictions (n,)), refitted on
    `draws` permutations of y (n,) from `rng` (module docstring)."""
    operators = [linear_operator(c, y, o, seed) for c, o in zip(candidates, observed, strict=True)]
    capped = any(
        op is None and not (orientation_only(c.model, c.matrix) and c.model == "ridge")
        for c, op in zip(candidates, operators, strict=True)
    )
    total = min(draws, REFIT_DRAWS) if capped else draws
    threshold = best - _TOLERANCE * max(1.0, abs(best))
    count, done = 0, 0
    while done < total:
        size = min(_BLOCK, total - done)
        order = rng.permuted(np.tile(np.arange(y.shape[0]), (size, 1)), axis=1)
        ys = y[order]
        top = np.full(size, -np.inf)
        for candidate, operator in zip(candidates, operators, strict=True):
            values = permuted_predictions(candidate, ys, seed, operator)
            signed = sign * _row_correlations(values, ys, kind)
            top = np.maximum(top, np.where(np.isnan(signed), -np.inf, signed))
        count += int(np.count_nonzero(top >= threshold))
        done += size
    return SelectionPermutation(
        p=(1 + count) / (1 + total),
        n_permutations=total,
        capped=capped,
        min_attainable_p=1.0 / (1 + total),
    )
