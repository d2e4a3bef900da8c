"""The morphology_varies guard: homogeneous scratch makes a claim inconclusive."""

from __future__ import annotations

import pytest
from scipy import stats

from gate_service.claims import evaluate_claim
from producers.synthetic import PAIRWISE
from producers.synthetic.models import PairwiseConfig
from tests.claims.datasets import SPECS, claim, from_rows, oracle, pairwise


def _law(**fields):
    base = dict(
        kind="association",
        experiment=PAIRWISE,
        outcome="transfer_gain",
        x={"covariate": "distance"},
        direction="negative",
        n_boot=500,
        requires=["morphology_varies"],
    )
    return claim(**{**base, **fields})


def _homogeneous():
    """Pairs whose targets all have the same from-scratch success."""
    rows = []
    for i in range(6):
        for j in range(6):
            if i != j:
                d = abs(i - j) / 2
                transfer = max(0.0, 0.6 - 0.05 * d)
                rows.append(
                    (
                        {"source": f"b{i}", "target": f"b{j}"},
                        0,
                        {
                            "success_transfer": transfer,
                            "success_scratch": 0.4,
                            "transfer_gain": transfer - 0.4,
                            "n_eval": 50,
                        },
                        {
                            "distance": d,
                            "class_match": True,
                            "source_class": "arm",
                            "target_class": "arm",
                        },
                    )
                )
    return from_rows(SPECS[PAIRWISE], rows)


def test_varying_scratch_lets_the_claim_stand() -> None:
    data = pairwise(PairwiseConfig(n_bodies=8, seeds=2, distance_slope=-0.8, interaction_sd=0.2))
    evaluation = evaluate_claim(_law(), data)
    assert evaluation.verdict == "pass", evaluation.reason
    entry = evaluation.tests["homogeneity"]
    assert entry["measure"] == "success_scratch" and entry["method"] == "chi2"
    assert entry["df"] == 7 and entry["p"] < 0.05
    # successes / failures per target as a k x 2 contingency table; the scratch run of a
    # target is shared by all of its pairs, so it counts once, not once per pair
    successes: dict[str, float] = {}
    trials: dict[str, float] = {}
    for unit in data.table.units:
        target = unit.unit["target"]
        if target in trials:
            continue
        m = unit.measures["n_eval"]
        successes[target] = unit.measures["success_scratch"] * m
        trials[target] = m
    table = [[successes[t], trials[t] - successes[t]] for t in sorted(trials)]
    chi2 = stats.chi2_contingency(table, correction=False).statistic
    assert entry["statistic"] == pytest.approx(chi2)


def test_homogeneous_scratch_is_inconclusive() -> None:
    evaluation = evaluate_claim(_law(), _homogeneous())
    assert evaluation.verdict == "inconclusive"
    assert evaluation.reason.startswith(
        "morphology_varies: success_scratch does not differ across targets"
    )
    entry = evaluation.tests["homogeneity"]
    assert entry == {**entry, "statistic": 0.0, "df": 5, "p": 1.0, "measure": "success_scratch"}
    assert entry["verdict_without_guard"] == "pass"
    assert evaluation.estimate is not None  # the claim's own numbers are still reported


def test_real_measure_uses_anova_over_units() -> None:
    data = pairwise(PairwiseConfig(n_bodies=6, seeds=2))
    evaluation = evaluate_claim(_law(requires_measure="transfer_gain"), data)
    entry = evaluation.tests["homogeneity"]
    assert entry["method"] == "anova" and entry["df"] == 5 and entry["df_denominator"] == 24


def test_one_unit_per_target_uses_replicate_rows() -> None:
    spec = claim(
        kind="beats_baseline",
        experiment="oracle.v1",
        outcome="gain",
        predictor={"model": "ridge", "features": "target"},
        n_boot=500,
        requires=["morphology_varies"],
        requires_measure="gain",
    )
    evaluation = evaluate_claim(spec, oracle(12))
    entry = evaluation.tests["homogeneity"]
    assert entry["method"] == "anova"
    assert (entry["df"], entry["df_denominator"]) == (11, 24)  # 12 bodies x 3 seeds


def test_descriptive_claims_stay_descriptive() -> None:
    spec = claim(
        kind="variance_components",
        experiment=PAIRWISE,
        outcome="transfer_gain",
        factors=["target", "source"],
        requires=["morphology_varies"],
    )
    evaluation = evaluate_claim(spec, _homogeneous())
    assert evaluation.verdict == "descriptive"
    assert evaluation.tests["homogeneity"]["p"] == 1.0


def test_a_shared_scratch_run_counts_once() -> None:
    """28 pairs reporting one target's scratch run must not multiply its trials by 28."""
    data = pairwise(PairwiseConfig(n_bodies=8, seeds=1, distance_slope=-0.8))
    entry = evaluate_claim(_law(), data).tests["homogeneity"]
    per_target = {u.unit["target"]: u for u in data.table.units}
    table = [
        [u.measures["success_scratch"] * u.measures["n_eval"],
         (1 - u.measures["success_scratch"]) * u.measures["n_eval"]]
        for _, u in sorted(per_target.items())
    ]
    assert entry["statistic"] == pytest.approx(stats.chi2_contingency(table, correction=False).statistic)
