"""Overdispersion: a hand-computed chi-square, planted source effects, pure binomial noise."""

from __future__ import annotations

import pytest
from scipy import stats

from gate_service.claims import evaluate_claim
from producers.synthetic import PAIRWISE
from producers.synthetic.models import PairwiseConfig
from schemas import ExperimentSpec
from tests.claims.datasets import claim, from_rows, pairwise

GROUPS = ExperimentSpec.model_validate(
    {
        "name": "groups.v1",
        "unit_keys": ["g", "u"],
        "replicate_key": "seed",
        "measures": {"p": {"type": "proportion", "trials": "m"}, "m": {"type": "count"}},
    }
)


def _spec(**fields):
    base = dict(
        kind="overdispersion", experiment=PAIRWISE, outcome="success_transfer", group_by="target"
    )
    return claim(**{**base, **fields})


def test_hand_computed_chi_square_on_pooled_units() -> None:
    # unit (a, 1) has two replicates: pooled (0.2 * 10 + 0.4 * 10) / 20 = 0.3 over m = 20
    rows = [
        ({"g": "a", "u": "1"}, 0, {"p": 0.2, "m": 10}, {}),
        ({"g": "a", "u": "1"}, 1, {"p": 0.4, "m": 10}, {}),
        ({"g": "a", "u": "2"}, 0, {"p": 0.7, "m": 20}, {}),
        ({"g": "b", "u": "1"}, 0, {"p": 0.5, "m": 10}, {}),
        ({"g": "b", "u": "2"}, 0, {"p": 0.5, "m": 10}, {}),
        ({"g": "b", "u": "3"}, 0, {"p": 0.2, "m": 10}, {}),
    ]
    evaluation = evaluate_claim(
        claim(kind="overdispersion", experiment="groups.v1", outcome="p", group_by="g"),
        from_rows(GROUPS, rows),
    )
    mean_a = (0.3 * 20 + 0.7 * 20) / 40
    chi_a = (20 * (0.3 - mean_a) ** 2 + 20 * (0.7 - mean_a) ** 2) / (mean_a * (1 - mean_a))
    mean_b = 1.2 / 3
    chi_b = 10 * ((0.5 - mean_b) ** 2 * 2 + (0.2 - mean_b) ** 2) / (mean_b * (1 - mean_b))
    test = evaluation.tests["overdispersion"]
    assert test["chi2"] == pytest.approx(chi_a + chi_b)
    assert test["df"] == 3
    assert test["ratio"] == pytest.approx((chi_a + chi_b) / 3)
    assert test["p"] == pytest.approx(stats.chi2.sf(chi_a + chi_b, 3))
    assert [g["group"] for g in test["per_group"]] == ["a", "b"]
    assert evaluation.metric is not None and evaluation.metric.name == "variance_ratio"
    assert evaluation.estimate == pytest.approx(test["ratio"])
    assert (evaluation.n_units, evaluation.n_rows) == (5, 6)
    assert evaluation.ci is None and evaluation.bootstrap is None
    assert evaluation.verdict == ("pass" if test["p"] < 0.05 else "fail")


def test_planted_source_effects_pass() -> None:
    data = pairwise(PairwiseConfig(n_bodies=8, seeds=1, source_sd=0.6))
    evaluation = evaluate_claim(_spec(), data)
    assert evaluation.verdict == "pass", evaluation.reason
    assert evaluation.tests["overdispersion"]["ratio"] > 1.5


@pytest.mark.parametrize("dataset_seed", [0, 1])
def test_binomial_noise_alone_fails(dataset_seed: int) -> None:
    config = PairwiseConfig(n_bodies=8, seeds=1, seed_sd=0.0, dataset_seed=dataset_seed)
    evaluation = evaluate_claim(_spec(), pairwise(config))
    assert evaluation.verdict == "fail", evaluation.reason
    assert "no overdispersion at alpha = 0.05" in evaluation.reason


def test_single_unit_groups_are_inconclusive() -> None:
    data = pairwise(PairwiseConfig(n_bodies=6, seeds=1))
    evaluation = evaluate_claim(_spec(where={"source": "b00"}), data)
    assert evaluation.verdict == "inconclusive"
    assert "no degrees of freedom" in evaluation.reason
    assert evaluation.tests["overdispersion"]["ratio"] is None
