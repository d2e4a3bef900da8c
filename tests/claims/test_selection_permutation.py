"""`selection_permutation`: the refit permutation test of a best_of selection.

Checked against a plain loop over the production path (`predictors.cross_validated` on
each permuted outcome, `resampling.point_correlation`, the best taken again) on the same
permutations, which it must reproduce exactly, and against
`scipy.stats.permutation_test`'s exact enumeration of all 720 pairings at n = 6."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from gate_service.claims import selection_permutation
from gate_service.claims.predictors import cross_validated
from gate_service.claims.resampling import point_correlation
from gate_service.claims.selection_permutation import (
    REFIT_DRAWS,
    Candidate,
    selection_permutation_test,
)


def _loop_p(candidates, y, kind, sign, draws, seed, rng_seed):
    """The definition, one permutation at a time, in the test's order of draws."""

    def best_of(values):
        metrics = [
            point_correlation(
                cross_validated(c.model, c.matrix, values, c.fold_ids, seed), values, kind
            )
            for c in candidates
        ]
        return max(sign * m for m in metrics if m is not None)

    observed = best_of(y)
    rng = np.random.default_rng(rng_seed)
    order = rng.permuted(np.tile(np.arange(y.shape[0]), (draws, 1)), axis=1)
    block = list(y[order])  # the test's draws: one block (draws <= its block of 2,000)
    count = sum(best_of(p) >= observed - 1e-12 * max(1.0, abs(observed)) for p in block)
    return observed, (1 + count) / (1 + draws)


def _test(candidates, y, kind, sign, draws, seed=0, rng_seed=11):
    observed = [cross_validated(c.model, c.matrix, y, c.fold_ids, seed) for c in candidates]
    best = max(sign * m for m in (point_correlation(o, y, kind) for o in observed) if m is not None)
    return best, selection_permutation_test(
        candidates,
        observed,
        y,
        kind=kind,
        sign=sign,
        best=best,
        draws=draws,
        rng=np.random.default_rng(rng_seed),
        seed=seed,
    )


def _data(n: int, seed: int = 3):
    rng = np.random.default_rng(seed)
    features = rng.normal(size=(n, 3))
    y = 0.5 * features[:, 0] + rng.normal(size=n)
    return features, y


@pytest.mark.parametrize("kind", ["spearman", "pearson"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_it_reproduces_the_refit_loop_exactly(kind: str, sign: float) -> None:
    features, y = _data(14)
    louo = np.arange(14, dtype=np.int64)
    groups = np.repeat(np.arange(7, dtype=np.int64), 2)
    candidates = [
        Candidate("ridge", features[:, :1], louo),  # an orientation
        Candidate("ridge", features[:, :2], louo),  # the closed form
        Candidate("ridge", features[:, 1:], groups),  # per-fold fits, leave-one-group-out
        Candidate("knn", features, louo),  # neighbour means
    ]
    best, test = _test(candidates, y, kind, sign, draws=50)
    observed, expected = _loop_p(candidates, y, kind, sign, 50, 0, 11)
    assert best == pytest.approx(observed, abs=1e-12)
    assert test.p == expected and not test.capped and test.n_permutations == 50


def test_models_not_linear_in_y_are_refitted_and_capped(monkeypatch: pytest.MonkeyPatch) -> None:
    assert REFIT_DRAWS == 199
    monkeypatch.setattr(selection_permutation, "REFIT_DRAWS", 19)  # 19 forests of 8 folds
    features, y = _data(8)
    candidates = [Candidate("random_forest", features[:, :2], np.arange(8, dtype=np.int64))]
    _, test = _test(candidates, y, "spearman", 1.0, draws=5_000)
    assert test.capped and test.n_permutations == 19
    assert test.min_attainable_p == 1.0 / 20
    _, expected = _loop_p(candidates, y, "spearman", 1.0, 19, 0, 11)
    assert test.p == expected


def test_it_agrees_with_scipy_exact_enumeration_at_n_6() -> None:
    features, y = _data(6, seed=8)
    louo = np.arange(6, dtype=np.int64)
    candidates = [
        Candidate("ridge", features[:, :1], louo),
        Candidate("ridge", features[:, 1:], louo),
    ]

    def statistic(values: np.ndarray) -> float:
        return max(
            point_correlation(
                cross_validated(c.model, c.matrix, values, c.fold_ids, 0), values, "pearson"
            )
            or -math.inf
            for c in candidates
        )

    exact = stats.permutation_test(
        (y,), statistic, permutation_type="pairings", alternative="greater", n_resamples=10_000
    )
    _, test = _test(candidates, y, "pearson", 1.0, draws=20_000)
    # scipy lists all 6! = 720 pairings (the observed one among them); ours draws 20,000
    standard_error = math.sqrt(exact.pvalue * (1 - exact.pvalue) / 20_000)
    assert abs(test.p - exact.pvalue) < 4 * standard_error + 1e-4
    assert 0.0 < exact.pvalue < 1.0
