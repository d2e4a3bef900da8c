"""The p a verdict rests on (`claims.deciding.decision_p`), by kind, by hand."""

from __future__ import annotations

from typing import Any

import pytest

from gate_service.claims import evaluate_claim
from gate_service.claims.deciding import decision_p
from producers.synthetic import PAIRWISE, SAMEBODY
from schemas.verdicts import DecisionP, Evaluation
from tests.claims.datasets import SPECS, claim, from_rows


def _evaluation(verdict: str = "pass", **fields: Any) -> Evaluation:
    return Evaluation.model_validate({"verdict": verdict, "reason": "r", **fields})


CONTRAST = claim(
    kind="contrast", experiment=SAMEBODY, measures=["gain_same", "gain_cross"], direction="greater"
)
ASSOCIATION = claim(
    kind="association",
    experiment=PAIRWISE,
    outcome="transfer_gain",
    x={"covariate": "distance"},
    direction="negative",
)


def test_a_contrast_rests_on_the_larger_of_its_interval_and_sign_flip_p() -> None:
    flip = {"sign_flip": {"p": 0.03125, "exact": True, "min_attainable_p": 0.03125}}
    small_n = _evaluation(p_boot=0.0002, estimate=0.3, tests=flip)
    assert decision_p(CONTRAST, small_n) == DecisionP(p=0.03125, test="sign_flip")
    large_n = _evaluation(p_boot=0.004, estimate=0.3, tests={"sign_flip": {"p": 0.0001}})
    assert decision_p(CONTRAST, large_n) == DecisionP(p=0.004, test="bootstrap")


def test_the_wrong_side_is_no_evidence() -> None:
    # a two-sided p_boot of 0.001 with the estimate above 0, for a claim of a negative law
    wrong = _evaluation("fail", p_boot=0.001, estimate=0.4)
    assert decision_p(ASSOCIATION, wrong) == DecisionP(p=1.0, test="direction")
    right = _evaluation(p_boot=0.001, estimate=-0.4)
    assert decision_p(ASSOCIATION, right) == DecisionP(p=0.001, test="bootstrap")


def test_flatness_needs_its_allowance_and_beats_baseline_its_within_class_check() -> None:
    flatness = claim(
        kind="flatness",
        experiment="synthetic.diversity_uncontrolled.v1",
        outcome="success_fewshot",
        x="k",
        curve_by="heldout",
    )
    too_flat = _evaluation(
        "fail",
        p_boot=0.001,
        estimate=0.5,
        tests={"flatness": {"fraction_flat": 0.5, "allowance": 0.3333}},
    )
    assert decision_p(flatness, too_flat) == DecisionP(p=1.0, test="allowance")
    rising = _evaluation(
        p_boot=0.001, estimate=0.5, tests={"flatness": {"fraction_flat": 0.2, "allowance": 0.3333}}
    )
    assert decision_p(flatness, rising) == DecisionP(p=0.001, test="bootstrap")
    beats = claim(
        kind="beats_baseline",
        experiment=PAIRWISE,
        outcome="transfer_gain",
        predictor={"covariate": "distance", "sign": -1},
        baselines=["target_prior", "within_class"],
    )
    within = {"within_class": {"ci": [0.01, 0.6], "metric": 0.3, "p_boot": 0.03}}
    assert decision_p(beats, _evaluation(p_boot=0.002, estimate=0.2, tests=within)) == (
        DecisionP(p=0.03, test="within_class")
    )
    unlisted = claim(
        kind="beats_baseline",
        experiment=PAIRWISE,
        outcome="transfer_gain",
        predictor={"covariate": "distance", "sign": -1},
        baselines=["target_prior"],
    )
    assert decision_p(unlisted, _evaluation(p_boot=0.002, estimate=0.2, tests=within)) == (
        DecisionP(p=0.002, test="bootstrap")
    )


def test_overdispersion_descriptive_inconclusive_and_other_conditions() -> None:
    spread = claim(
        kind="overdispersion", experiment=PAIRWISE, outcome="success_transfer", group_by="target"
    )
    chi2 = _evaluation(tests={"overdispersion": {"p": 0.004, "df": 10}})
    assert decision_p(spread, chi2) == DecisionP(p=0.004, test="overdispersion")
    components = claim(
        kind="variance_components",
        experiment=PAIRWISE,
        outcome="transfer_gain",
        factors=["target", "source"],
    )
    assert decision_p(components, _evaluation("descriptive")) is None
    assert decision_p(CONTRAST, _evaluation("inconclusive", p_boot=0.001, estimate=1.0)) is None
    # every test rejects, yet the claim failed: a condition that is no test decided it
    failed = _evaluation("fail", p_boot=0.001, estimate=0.3, tests={"sign_flip": {"p": 0.002}})
    assert decision_p(CONTRAST, failed) == DecisionP(p=1.0, test="condition")


@pytest.mark.parametrize(
    ("differences", "verdict"),
    [([0.1, 0.2, 0.3, 0.4, 0.5], "fail"), ([0.1, 0.2, 0.3, 0.4, 0.5, 0.25], "pass")],
)
def test_the_evaluator_sets_it(differences: list[float], verdict: str) -> None:
    rows = [
        ({"seed": str(i)}, None, {"gain_same": 1.0 + d, "gain_cross": 1.0}, {})
        for i, d in enumerate(differences)
    ]
    evaluation = evaluate_claim(CONTRAST, from_rows(SPECS[SAMEBODY], rows))
    assert evaluation.verdict == verdict
    n = len(differences)
    assert evaluation.decision_p == DecisionP(p=2 / 2**n, test="sign_flip")


def test_a_best_of_on_iid_units_rests_on_the_larger_of_bonferroni_and_permutation_p() -> None:
    best_of = claim(
        kind="best_of",
        experiment=PAIRWISE,
        outcome="transfer_gain",
        candidates=[
            {"model": "ridge", "features": "target", "label": "a"},
            {"model": "knn", "features": "target", "label": "b"},
        ],
    )
    # one-sided permutation p 0.004 at level 0.025: 0.008 on the two-sided scale
    permutation = {"permutation": {"p": 0.004, "p_decision": 0.008, "level": 0.025}}
    binds = _evaluation(p_boot=0.002, estimate=0.6, tests=permutation)
    assert decision_p(best_of, binds) == DecisionP(p=0.008, test="permutation")
    bonferroni = _evaluation(p_boot=0.02, estimate=0.6, tests=permutation)
    assert decision_p(best_of, bonferroni) == DecisionP(p=0.02, test="bootstrap")
