"""A binary or near-degenerate outcome: the permutation test conditional on the event count."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from calibration.rare import UNITS, _data
from calibration.schemes import PAIRS
from calibration.schemes import body_pairs_data as pairs_data
from gate_service.claims import evaluate_claim
from tests.claims.datasets import claim


def _spec(experiment: str = UNITS.name, **fields):
    return claim(kind="association", experiment=experiment, outcome="y", x={"covariate": "x"},
                 metric="pearson", n_boot=500, **fields)


def test_one_event_in_40_units_is_too_few() -> None:
    x = np.linspace(-1.0, 1.0, 40)
    y = np.zeros(40)
    y[-1] = 1.0  # the single event at the largest x: the most extreme arrangement
    evaluation = evaluate_claim(_spec(), _data(x, y))
    assert evaluation.verdict == "inconclusive"
    assert "1 event: too few: at n = 40 the smallest attainable exact permutation p is 0.05" \
        in evaluation.reason
    entry = evaluation.tests["permutation"]
    assert entry["exact"] is True and entry["n_permutations"] == 40
    assert entry["min_attainable_p"] == pytest.approx(2 / 40)


def test_the_exact_conditional_p_decides_and_equals_a_hand_count() -> None:
    rng = np.random.default_rng(3)
    x = rng.normal(size=25)
    y = np.zeros(25)
    y[np.argsort(x)[-4:]] = 1.0  # the 4 events at the 4 largest x
    evaluation = evaluate_claim(_spec(direction="positive"), _data(x, y))
    entry = evaluation.tests["permutation"]
    # only the observed event set reaches its sum of x: p = 1 / C(25, 4)
    assert entry["p"] == pytest.approx(1 / math.comb(25, 4))
    assert evaluation.verdict == "pass" and "exact permutation" in evaluation.reason
    assert evaluation.estimate == pytest.approx(stats.pearsonr(x, y).statistic)


def test_a_rare_outcome_under_a_dependent_design_is_inconclusive() -> None:
    source, target = np.array([(s, t) for s in range(6) for t in range(6) if s != t]).T
    x = np.arange(source.size, dtype=float)
    y = np.zeros(source.size)
    y[:3] = 1.0
    evaluation = evaluate_claim(_spec(PAIRS.name), pairs_data(source, target, x, y))
    assert evaluation.verdict == "inconclusive"
    assert evaluation.reason.startswith("3 events: too few for a shared bootstrap")


def test_eventless_draws_are_counted_in_a_warning() -> None:
    rng = np.random.default_rng(0)
    x = rng.normal(size=40)
    y = np.zeros(40)
    y[:3] = 1.0
    evaluation = evaluate_claim(_spec(), _data(x, y))
    dropped = evaluation.tests["bootstrap"]["n_degenerate"]
    assert dropped > 0
    assert any(w.startswith(f"bootstrap: {dropped} of 500 draws") for w in evaluation.warnings)
