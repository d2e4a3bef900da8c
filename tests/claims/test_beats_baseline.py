"""beats_baseline: planted and null predictors, the class-bit oracle, within-class rule."""

from __future__ import annotations

import numpy as np
import pytest

from calibration.beats_baseline import tied_claim, tied_dataset
from gate_service.claims import ClaimRefused, evaluate_claim
from producers.synthetic import PAIRWISE
from producers.synthetic.models import PairwiseConfig
from schemas import ExperimentSpec
from tests.claims.datasets import claim, from_rows, oracle, pairwise

N_BOOT = 800
NAMES = ["target_prior", "scratch_only", "class_bit", "within_class", "zero_correlation"]


def _distance(**fields):
    base = dict(
        kind="beats_baseline",
        experiment=PAIRWISE,
        outcome="transfer_gain",
        predictor={"covariate": "distance", "sign": -1},
        n_boot=N_BOOT,
        bootstrap={"scheme": "cluster", "keys": ["target"]},
        scheme_exception="the test exercises this scheme on the synthetic pairs",
    )
    return claim(**{**base, **fields})


def _world(slope: float, dataset_seed: int = 0):
    return pairwise(
        PairwiseConfig(
            n_bodies=8, seeds=2, distance_slope=slope, interaction_sd=0.2, dataset_seed=dataset_seed
        )
    )


@pytest.mark.parametrize("dataset_seed", [0, 1])
def test_planted_distance_beats_every_baseline(dataset_seed: int) -> None:
    evaluation = evaluate_claim(_distance(), _world(-0.8, dataset_seed))
    assert evaluation.verdict == "pass", evaluation.reason
    assert [b.name for b in evaluation.baselines] == NAMES
    competing = {
        b.name: b.value
        for b in evaluation.baselines
        if b.name not in ("within_class",) and b.value is not None
    }
    assert evaluation.strongest_baseline == max(competing, key=lambda k: competing[k])
    assert evaluation.metric is not None and evaluation.metric.value is not None
    assert evaluation.estimate == pytest.approx(
        evaluation.metric.value - competing[evaluation.strongest_baseline], abs=1e-12
    )
    assert evaluation.n_clusters == 8 and evaluation.n_units == 56
    assert evaluation.power is not None and evaluation.power.mde is not None


@pytest.mark.parametrize("dataset_seed", [0, 1, 2])
def test_null_distance_fails(dataset_seed: int) -> None:
    evaluation = evaluate_claim(_distance(), _world(0.0, dataset_seed))
    assert evaluation.verdict == "fail", evaluation.reason
    assert "does not lie above the margin +0.000" in evaluation.reason


def test_oracle_predicts_class_and_loses_to_the_trivial_baselines() -> None:
    spec = claim(
        kind="beats_baseline",
        experiment="oracle.v1",
        outcome="gain",
        predictor={"model": "ridge", "features": "target"},
        n_boot=N_BOOT,
    )
    evaluation = evaluate_claim(spec, oracle())
    assert evaluation.verdict == "fail", evaluation.reason
    values = {b.name: b for b in evaluation.baselines}
    # scratch success and the class bit both carry exactly the class: 2-valued predictions
    assert values["class_bit"].value == pytest.approx(values["scratch_only"].value)
    assert values["class_bit"].value is not None and values["class_bit"].value > 0.8
    assert evaluation.strongest_baseline in ("scratch_only", "class_bit")
    assert values["target_prior"].value is None
    assert "identical to the claim's predictor" in (values["target_prior"].note or "")


def test_unlisted_baselines_are_reported_but_do_not_compete() -> None:
    spec = claim(
        kind="beats_baseline",
        experiment="oracle.v1",
        outcome="gain",
        predictor={"model": "knn", "features": "target"},
        n_boot=N_BOOT,
        baselines=["target_prior"],
    )
    evaluation = evaluate_claim(spec, oracle())
    values = {b.name: b for b in evaluation.baselines}
    assert "reported only" in (values["class_bit"].note or "")
    assert values["class_bit"].value is not None
    # its one listed baseline is the claim's own predictor: skipped, said, and with no
    # baseline left but zero the claim is inconclusive
    assert evaluation.warnings == (
        "baseline target_prior skipped: identical to the claim's predictor (features: target)",
    )
    assert evaluation.verdict == "inconclusive"
    assert evaluation.reason.startswith("none of the listed baselines (target_prior) applies")
    only_zero = evaluate_claim(spec.model_copy(update={"baselines": ()}), oracle())
    assert only_zero.strongest_baseline == "zero_correlation" and not only_zero.warnings
    assert only_zero.verdict in ("pass", "fail")


def test_random_forest_under_leave_one_group_out_is_deterministic() -> None:
    spec = claim(
        kind="beats_baseline",
        experiment="oracle.v1",
        outcome="gain",
        predictor={
            "model": "random_forest",
            "features": "target",
            "cv": {"leave_one_group_out": "fold"},
        },
        baselines=["class_bit"],
        n_boot=N_BOOT,
        seed=3,
    )
    data = oracle(16)
    first, second = evaluate_claim(spec, data), evaluate_claim(spec, data)
    assert first == second
    assert first.verdict in ("pass", "fail")


TARGETS = ExperimentSpec.model_validate(
    {
        "name": "targets.v1",
        "unit_keys": ["target"],
        "measures": {"y": {"type": "real"}},
        "covariates": {"x": "real", "target_class": "category"},
        "roles": {"target": "target", "class": "target_class"},
    }
)


def _class_driven():
    """y and x both rise with class; inside a class x says nothing about y."""
    rng = np.random.default_rng(4)
    rows = []
    for i in range(30):
        group = ("arm", "legged", "humanoid")[i % 3]
        shift = {"arm": 2.0, "legged": 1.0, "humanoid": 0.0}[group]
        rows.append(
            (
                {"target": f"t{i:02d}"},
                None,
                {"y": shift + float(rng.normal(0, 0.3))},
                {"x": shift + float(rng.normal(0, 0.3)), "target_class": group},
            )
        )
    return from_rows(TARGETS, rows)


def test_within_class_rule_blocks_only_when_listed() -> None:
    data = _class_driven()
    common = dict(
        kind="beats_baseline",
        experiment="targets.v1",
        outcome="y",
        predictor={"covariate": "x"},
        n_boot=N_BOOT,
    )
    listed = evaluate_claim(claim(**common, baselines=["within_class"]), data)
    assert listed.tests["within_class"]["class"] == "arm"
    assert listed.tests["within_class"]["n_units"] == 10
    assert listed.tests["within_class"]["ci"][0] <= 0
    assert listed.verdict == "fail"
    assert "does not survive inside one class" in listed.reason
    unlisted = evaluate_claim(claim(**common, baselines=[]), data)  # zero alone competes
    assert unlisted.verdict == "pass", unlisted.reason
    # the class bit (from covariate target_class) is the strongest when it competes
    with_bit = evaluate_claim(claim(**common), data)
    assert with_bit.strongest_baseline == "class_bit"
    assert with_bit.verdict == "fail"


def test_unknown_entity_is_refused() -> None:
    data = _world(-0.8)
    entities = {kind: dict(list(named.items())[1:]) for kind, named in data.entities.items()}
    spec = _distance(predictor={"model": "ridge", "features": "pair_difference"})
    with pytest.raises(ClaimRefused, match=r"^entities\.synthetic_body\.b00: unknown entity"):
        evaluate_claim(spec, type(data)(data.experiment, data.table, data.rows, entities))


def test_missing_entities_leave_target_prior_unavailable_not_refused() -> None:
    data = _world(-0.8)
    bare = type(data)(data.experiment, data.table, data.rows, {})
    evaluation = evaluate_claim(_distance(), bare)
    values = {b.name: b for b in evaluation.baselines}
    assert values["target_prior"].value is None
    assert "unknown entity" in (values["target_prior"].note or "")
    assert values["class_bit"].value is not None  # from the covariate target_class


def test_too_few_units_is_inconclusive() -> None:
    evaluation = evaluate_claim(
        _distance(bootstrap={"scheme": "iid"}, where={"source": "b00", "target": ["b01", "b02"]}),
        _world(-0.8),
    )
    assert evaluation.verdict == "inconclusive"
    assert evaluation.reason == "2 independent units: a correlation needs at least 5"


def test_the_claim_must_beat_every_baseline_not_only_the_strongest() -> None:
    # 400 targets: the claim's covariate and scratch success are equally good copies of the
    # driver; the target's feature is the covariate plus a little noise (slightly worse, with
    # a narrow gap to the claim). This dataset is one where the old rule passed the claim.
    spec = tied_claim().model_copy(update={"n_boot": 2000})
    evaluation = evaluate_claim(spec, tied_dataset(np.random.default_rng(2)))
    values = {b.name: b for b in evaluation.baselines}
    prior, scratch = values["target_prior"], values["scratch_only"]
    assert evaluation.strongest_baseline == "target_prior"
    assert prior.value is not None and scratch.value is not None and prior.value > scratch.value
    # against the strongest alone the claim would pass: its gap's interval lies above 0 ...
    assert prior.gap_ci is not None and prior.gap_ci[0] > 0.0
    # ... but scratch_only, a little weaker at its point, is not beaten
    assert scratch.gap_ci is not None and scratch.gap_ci[0] <= 0.0
    assert evaluation.verdict == "fail", evaluation.reason
    assert "scratch_only binds" in evaluation.reason
    assert evaluation.tests["intersection_union"]["binding"] == "scratch_only"
    assert evaluation.tests["intersection_union"]["competing"] == [
        "target_prior",
        "scratch_only",
        "zero_correlation",
    ]
    # the verdict's interval is the minimum gap's: never above the lowest single gap's
    assert evaluation.ci is not None and evaluation.ci[0] <= scratch.gap_ci[0]
    assert evaluation.metric is not None and evaluation.metric.value is not None
    for entry in (prior, scratch, values["zero_correlation"]):
        assert entry.value is not None
        assert entry.gap == pytest.approx(evaluation.metric.value - entry.value, abs=1e-12)
    assert evaluation.estimate == pytest.approx(prior.gap, abs=1e-12)
    assert values["class_bit"].gap is None and values["within_class"].gap is None


def test_every_baseline_reports_its_gap_and_cross_validation() -> None:
    evaluation = evaluate_claim(_distance(), _world(-0.8))
    values = {b.name: b for b in evaluation.baselines}
    for name in ("target_prior", "scratch_only", "class_bit"):
        assert values[name].cv == "leave_one_unit_out"
        assert values[name].gap is not None and values[name].gap_ci is not None
    assert values["zero_correlation"].cv is None and values["zero_correlation"].gap_ci is not None
    # a cluster t interval of the minimum could sit above a single gap's; the verdict's never does
    assert evaluation.bootstrap is not None and evaluation.bootstrap.interval != "percentile"
    lows = [b.gap_ci[0] for b in evaluation.baselines if b.gap_ci is not None]
    assert evaluation.ci is not None and evaluation.ci[0] <= min(lows)
    assert evaluation.p_boot is not None
    assert evaluation.p_boot >= max(evaluation.tests["intersection_union"]["p"].values())
    assert evaluation.tests["cross_validation"] == {
        "claim": "none: the covariate is read as it is",
        "baselines": "leave_one_unit_out",
        "baselines_from": "the claim's cv",
    }


def test_baseline_cv_leaves_out_whole_targets() -> None:
    data = _world(-0.8)
    default = evaluate_claim(_distance(), data)
    by_target = evaluate_claim(_distance(baseline_cv={"leave_one_group_out": "target"}), data)
    values = {b.name: b for b in by_target.baselines}
    assert values["target_prior"].cv == "leave_one_group_out:target"
    assert by_target.tests["cross_validation"] == {
        "claim": "none: the covariate is read as it is",
        "baselines": "leave_one_group_out:target",
        "baselines_from": "baseline_cv",
    }
    before = {b.name: b.value for b in default.baselines}
    assert values["target_prior"].value != before["target_prior"]
    assert by_target.metric == default.metric  # the claim itself is unchanged


def test_a_model_claims_baselines_default_to_its_own_cv() -> None:
    spec = claim(
        kind="beats_baseline",
        experiment="oracle.v1",
        outcome="gain",
        predictor={"model": "ridge", "features": "target", "cv": {"leave_one_group_out": "fold"}},
        n_boot=N_BOOT,
    )
    evaluation = evaluate_claim(spec, oracle(16))
    assert evaluation.tests["cross_validation"] == {
        "claim": "leave_one_group_out:fold",
        "baselines": "leave_one_group_out:fold",
        "baselines_from": "the claim's cv",
    }
    assert {b.name: b.cv for b in evaluation.baselines}["class_bit"] == "leave_one_group_out:fold"


@pytest.mark.parametrize(
    ("baseline_cv", "message"),
    [
        ({"leave_one_group_out": "colour"}, r"^baseline_cv\.leave_one_group_out: 'colour' is not"),
        ({"leave_one_group_out": "distance"}, None),
    ],
)
def test_baseline_cv_is_checked_at_registration(baseline_cv: dict, message: str | None) -> None:
    from gate_service.claims import validate_against_experiment

    spec = _distance(baseline_cv=baseline_cv)
    experiment = _world(-0.8).experiment
    if message is None:
        validate_against_experiment(spec, experiment)
    else:
        with pytest.raises(ClaimRefused, match=message):
            validate_against_experiment(spec, experiment)


def test_baseline_cv_on_a_key_outside_the_unit_is_refused() -> None:
    from gate_service.claims import validate_against_experiment

    spec = _distance(
        baseline_cv={"leave_one_group_out": "source"},
        unit=["target"],
        unit_exception="targets only",
        bootstrap={"scheme": "iid"},
    )
    with pytest.raises(ClaimRefused, match=r"^baseline_cv\.leave_one_group_out"):
        validate_against_experiment(spec, _world(-0.8).experiment)


def _own(predictor: dict, **fields):
    from calibration.beats_baseline import OWN

    return claim(
        kind="beats_baseline",
        experiment=OWN.name,
        outcome="transfer_gain",
        predictor=predictor,
        metric="spearman",
        n_boot=200,
        **fields,
    )


#: 8 bodies, every ordered pair: (source, target, distance, target_f0, gain) per pair.
_BODIES = [f"b{i}" for i in range(8)]


def _own_table() -> list[tuple[str, str, float, float, float]]:
    rng = np.random.default_rng(7)
    f0 = dict(zip(_BODIES, rng.normal(size=len(_BODIES)), strict=True))
    effect = dict(zip(_BODIES, rng.normal(size=len(_BODIES)), strict=True))
    out = []
    for s in _BODIES:
        for t in _BODIES:
            if s != t:
                d = float(rng.normal())
                out.append((s, t, d, float(f0[t]), float(f0[t] + effect[s] + rng.normal())))
    return out


def _own_world():
    from calibration.beats_baseline import BODY, OWN

    rows = [
        (
            {"source": s, "target": t},
            None,
            {"transfer_gain": g, "success_scratch": 0.1 * _BODIES.index(t)},
            {"distance": d, "target_f0": f},
        )
        for s, t, d, f, g in _own_table()
    ]
    f0 = {t: f for _, t, _, f, _ in _own_table()}
    entities = {
        BODY: {
            b: {
                "class": "arm" if i % 2 else "legged",
                "features": {"f0": f0[b], "f1": float(np.sin(i))},
            }
            for i, b in enumerate(_BODIES)
        }
    }
    return from_rows(OWN, rows, entities)


@pytest.mark.parametrize(
    "predictor",
    [
        {"covariate": "target_f0"},
        {"model": "ridge", "features": ["target.f0"]},
        {"model": "ridge", "features": "target"},
    ],
)
def test_a_claim_on_the_targets_own_information_fails(predictor: dict) -> None:
    """Issue 25 #1: without the rule the covariate passes (the fitted target prior's gap
    interval excludes 0); with it the verdict is a fail that says why."""
    from calibration.beats_baseline import own_feature_dataset

    data = own_feature_dataset(np.random.default_rng(0))  # 29 bodies, 812 pairs
    evaluation = evaluate_claim(_own(predictor), data)
    check = evaluation.tests["same_information"]
    assert check["target_only"] is True
    assert evaluation.verdict == "fail", evaluation.reason
    if "covariate" in predictor:
        assert check["verdict_without_rule"] == "pass"
        assert "all the target's own information" in evaluation.reason
        prior = next(b for b in evaluation.baselines if b.name == "target_prior")
        assert prior.gap_ci is not None and prior.gap_ci[0] > 0.0


@pytest.mark.parametrize(
    ("predictor", "baselines"),
    [
        ({"covariate": "distance"}, None),  # varies within each target
        ({"model": "ridge", "features": ["target.f0", "distance"]}, None),
        ({"model": "ridge", "features": "pair_difference"}, None),
        ({"covariate": "target_f0"}, ["scratch_only"]),  # the target prior does not compete
    ],
)
def test_a_claim_with_information_beyond_the_target_is_not_flagged(predictor, baselines) -> None:
    fields = {} if baselines is None else {"baselines": baselines}
    evaluation = evaluate_claim(_own(predictor, **fields), _own_world())
    check = evaluation.tests["same_information"]
    assert check["target_only"] is False and check["inputs"] is None
    assert check["verdict_without_rule"] == evaluation.verdict


def test_one_unit_per_target_is_never_flagged() -> None:
    """On a per-target table every input is the target's: the rule does not apply."""
    evaluation = evaluate_claim(tied_claim(), tied_dataset(np.random.default_rng(0)))
    assert evaluation.tests["same_information"]["target_only"] is False
