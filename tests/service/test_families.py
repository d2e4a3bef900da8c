"""Holm and Benjamini–Hochberg against statsmodels and by hand; a family's verdicts, each
member entering with the p its own verdict rests on (`decision_p`)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient
from statsmodels.stats.multitest import multipletests

from gate_service.claims import evaluate_claim
from gate_service.verdicts.families import (
    FamilyMember,
    adjust,
    benjamini_hochberg,
    deciding_p,
    family_adjustment,
    holm,
)
from gate_service.verdicts.service import make_verdict
from schemas import ClaimEnvelope, ClaimSpec, ExperimentSpec, Verdict
from schemas.verdicts import DecisionP, SequentialLook
from tests.claims.datasets import from_rows


def test_hand_computed() -> None:
    # m = 4, sorted p: 0.01, 0.02, 0.03, 0.04
    assert holm([0.03, 0.01, 0.04, 0.02]) == pytest.approx([0.06, 0.04, 0.06, 0.06])
    assert benjamini_hochberg([0.03, 0.01, 0.04, 0.02]) == pytest.approx([0.04] * 4)
    assert holm([0.5, 0.6]) == [1.0, 1.0]


@pytest.mark.parametrize("seed", range(20))
@pytest.mark.parametrize(("method", "name"), [("holm", "holm"), ("bh", "fdr_bh")])
def test_against_statsmodels(seed: int, method: str, name: str) -> None:
    rng = np.random.default_rng(seed)
    p = rng.uniform(0, 0.2, size=int(rng.integers(1, 12))).tolist()
    if seed % 3 == 0:
        p[0] = p[-1]  # ties
    expected = multipletests(p, method=name)[1]
    assert adjust(p, method) == pytest.approx(expected.tolist(), abs=1e-12)


def test_unknown_method() -> None:
    with pytest.raises(ValueError, match="family_correction"):
        adjust([0.1], "bonferroni")


def _spec(name: str, **fields: object) -> ClaimSpec:
    body = {"name": name, "kind": "contrast", "experiment": "e", "measures": ["a", "b"], **fields}
    return ClaimEnvelope.model_validate({"claim": body}).claim


def _verdict(
    name: str,
    outcome: str,
    p: float | None,
    tests: dict[str, object] | None = None,
    *,
    test: str = "bootstrap",
) -> Verdict:
    return Verdict(
        claim=name,
        claim_version=1,
        kind="contrast",
        verdict=outcome,  # type: ignore[arg-type]
        reason="r",
        p_boot=p,
        decision_p=None if p is None else DecisionP(p=p, test=test),
        tests=tests or {},
        spec_hash="h",
        data_hash="d",
        gate_version="0",
        evaluated_at="t",
    )


def test_family_adjustment_by_hand() -> None:
    family = {"family": "paper", "family_correction": "holm"}
    a, b, c = _spec("a", **family), _spec("b", **family), _spec("c")
    claims = [
        FamilyMember("a", a, _verdict("a", "pass", 0.02)),
        FamilyMember("b", b, _verdict("b", "pass", 0.04)),
        FamilyMember("c", c, _verdict("c", "pass", 0.001)),  # no family: not a member
        FamilyMember("d", _spec("d", **family), None),  # no verdict yet: not a member
    ]
    # Holm over (0.02, 0.04): 0.04 and 0.04; both pass at alpha 0.05
    first = family_adjustment(claims, a, _verdict("a", "pass", 0.02))
    assert first is not None
    assert (first.members, first.p_raw, first.verdict, first.m) == (("a", "b"), 0.02, "pass", 2)
    assert first.p_adjusted == pytest.approx(0.04) and first.without_p == ()
    assert family_adjustment(claims, c, _verdict("c", "pass", 0.001)) is None
    # a new member evaluated now joins the family: Holm over (0.02, 0.04, 0.03) = 0.06 for a
    e = _spec("e", **family)
    joined = family_adjustment(claims, e, _verdict("e", "pass", 0.03))
    assert joined is not None and joined.members == ("a", "b", "e")
    assert joined.p_adjusted == pytest.approx(0.06) and joined.verdict == "fail"
    as_bh = _spec("a", family="paper", family_correction="bh")
    bh = family_adjustment(claims, as_bh, _verdict("a", "pass", 0.02))
    assert bh is not None and bh.correction == "bh" and bh.p_adjusted == pytest.approx(0.04)


def _look(verdict: Verdict, look_alpha: float) -> Verdict:
    record = SequentialLook(
        rule="open_ended",
        look=1,
        looks=None,
        information_fraction=None,
        alpha=0.05,
        alpha_spent=look_alpha / 2,
        look_alpha=look_alpha,
        boundary=None,
        final=verdict.verdict == "pass",
        units_seen=10,
    )
    return verdict.model_copy(update={"sequential": record})


def test_a_member_decided_at_a_look_enters_at_its_look_level() -> None:
    family = {"family": "f"}
    a, b = _spec("a", **family), _spec("b", **family)
    # a passed its look at 0.01 (p 0.004), b is no look (p 0.02): a enters as
    # 0.004 x 0.05 / 0.01 = 0.02; Holm over (0.02, 0.02): 0.04 for both, both pass
    own = _look(_verdict("a", "pass", 0.004), 0.01)
    claims = [FamilyMember("a", a, own), FamilyMember("b", b, _verdict("b", "pass", 0.02))]
    first = family_adjustment(claims, a, own)
    assert first is not None and first.look_alpha == pytest.approx(0.01)
    assert first.p_raw == pytest.approx(0.004) and first.p_adjusted == pytest.approx(0.04)
    assert first.verdict == "pass"
    other = family_adjustment(claims, b, _verdict("b", "pass", 0.02))
    assert other is not None and other.look_alpha is None
    assert other.p_adjusted == pytest.approx(0.04) and other.verdict == "pass"
    # at look level 0.004 a enters as 0.05: Holm over (0.02, 0.05) gives a
    # max(2 x 0.02, 0.05) = 0.05, not below alpha: it fails (its raw p passed alpha)
    late = _look(_verdict("a", "pass", 0.004), 0.004)
    adjusted = family_adjustment([FamilyMember("b", b, _verdict("b", "pass", 0.02))], a, late)
    assert adjusted is not None and adjusted.p_adjusted == pytest.approx(0.05)
    assert adjusted.verdict == "fail"
    # a look that could not cross (look_alpha 0) enters at 1
    shut = _look(_verdict("a", "fail", 0.004), 0.0)
    closed = family_adjustment([FamilyMember("b", b, _verdict("b", "pass", 0.02))], a, shut)
    assert closed is not None and closed.p_adjusted == pytest.approx(1.0)


def test_a_member_without_a_deciding_p_counts_at_p_1() -> None:
    family = {"family": "f"}
    a, b = _spec("a", **family), _spec("b", **family)
    claims = [
        FamilyMember("a", a, _verdict("a", "pass", 0.02)),
        FamilyMember("b", b, _verdict("b", "inconclusive", None)),
    ]
    adjusted = family_adjustment(claims, a, _verdict("a", "pass", 0.02))
    # Holm over (0.02, 1): 2 x 0.02, not 0.02 as a family of one
    assert adjusted is not None and adjusted.p_adjusted == pytest.approx(0.04)
    assert (adjusted.m, adjusted.without_p, adjusted.verdict) == (2, ("b",), "pass")
    other = family_adjustment(claims, b, _verdict("b", "inconclusive", None))
    assert other is not None and (other.p_raw, other.test, other.p_adjusted) == (None, None, 1.0)


def test_a_verdict_stored_without_decision_p_gets_it_from_its_own_tests() -> None:
    spec = _spec("a", direction="greater")
    stored = _verdict("a", "pass", 0.0002, {"sign_flip": {"p": 0.03125}})
    legacy = Verdict.model_validate_json(stored.model_dump_json(exclude={"decision_p"}))
    assert "decision_p" not in legacy.model_fields_set
    legacy = legacy.model_copy(update={"estimate": 0.3})
    assert deciding_p(spec, legacy) == DecisionP(p=0.03125, test="sign_flip")
    assert deciding_p(spec, stored) == DecisionP(p=0.0002, test="bootstrap")  # the field wins


# ---------------------------------------------------------------- through the evaluator

SEEDS = ExperimentSpec.model_validate(
    {
        "name": "families.v1",
        "description": "paired measures per seed",
        "unit_keys": ["seed", "arm"],
        "measures": {"a": {"type": "real"}, "b": {"type": "real"}},
    }
)


def _contrast(name: str, differences: list[float], **fields: Any) -> tuple[ClaimSpec, Verdict]:
    spec = ClaimEnvelope.model_validate(
        {
            "claim": {
                "name": name,
                "kind": "contrast",
                "experiment": SEEDS.name,
                "measures": ["a", "b"],
                "direction": "greater",
                "where": {"arm": name},
                **fields,
            }
        }
    ).claim
    rows = [
        ({"seed": str(i), "arm": name}, None, {"a": 1.0 + d, "b": 1.0}, {})
        for i, d in enumerate(differences)
    ]
    evaluation = evaluate_claim(spec, from_rows(SEEDS, rows))
    verdict = make_verdict(
        spec, evaluation, version=1, spec_hash="h", data_hash="d", preregistered=False
    )
    return spec, verdict


def test_three_n6_contrasts_are_adjusted_on_their_sign_flip_p() -> None:
    """Bootstrap p 0.0002 each (Holm 0.0006: all three would pass); the exact sign-flip p
    that also decides each verdict is 2/2^6 = 0.03125, and Holm over three is 0.09375."""
    differences = ([0.1, 0.2, 0.3, 0.4, 0.5, 0.25], [0.3] * 5 + [0.1], [0.2, 0.4] * 3)
    members, old_rule = [], []
    for name, d in zip("xyz", differences, strict=True):
        spec, verdict = _contrast(name, d, family="three", n_boot=10_000)
        assert verdict.verdict == "pass", verdict.reason
        bootstrap = verdict.tests["bootstrap"]
        p_bootstrap = bootstrap.get("p_bootstrap", verdict.p_boot)  # the bootstrap's own p
        assert p_bootstrap == pytest.approx(2 / 10_001)  # every draw above 0
        assert verdict.decision_p == DecisionP(p=2 / 64, test="sign_flip")
        members.append(FamilyMember(name, spec, verdict))
        old_rule.append(p_bootstrap)
    assert holm(old_rule) == pytest.approx([3 * 2 / 10_001] * 3)  # the old rule: all pass
    for member in members:
        assert member.verdict is not None
        adjusted = family_adjustment(members, member.spec, member.verdict)
        assert adjusted is not None
        assert (adjusted.p_raw, adjusted.test, adjusted.m) == (0.03125, "sign_flip", 3)
        assert adjusted.p_adjusted == pytest.approx(0.09375, abs=1e-15)
        assert adjusted.verdict == "fail"


def test_a_descriptive_member_counts_in_m() -> None:
    spec, verdict = _contrast("x", [0.1 * (i + 1) for i in range(10)], family="mixed")
    assert verdict.decision_p == DecisionP(p=2 / 1024, test="sign_flip")
    variance = ClaimEnvelope.model_validate(
        {
            "claim": {
                "name": "y",
                "kind": "variance_components",
                "experiment": SEEDS.name,
                "outcome": "a",
                "factors": ["seed", "arm"],
                "family": "mixed",
            }
        }
    ).claim
    rows = [
        ({"seed": str(i), "arm": arm}, None, {"a": float(i + 3 * j), "b": 0.0}, {})
        for i in range(4)
        for j, arm in enumerate(("p", "q", "r"))
    ]
    described = make_verdict(
        variance,
        evaluate_claim(variance, from_rows(SEEDS, rows)),
        version=1,
        spec_hash="h",
        data_hash="d",
        preregistered=False,
    )
    assert described.verdict == "descriptive" and described.decision_p is None
    members = [FamilyMember("x", spec, verdict), FamilyMember("y", variance, described)]
    adjusted = family_adjustment(members, spec, verdict)
    assert adjusted is not None
    # m = 2 (the descriptive member at p = 1): Holm 2 x 2/1024, not 2/1024
    assert (adjusted.m, adjusted.without_p, adjusted.verdict) == (2, ("y",), "pass")
    assert adjusted.p_adjusted == pytest.approx(4 / 1024, abs=1e-15)
    other = family_adjustment(members, variance, described)
    assert other is not None and other.verdict == "descriptive" and other.p_adjusted == 1.0


# ---------------------------------------------------------------- through the service


def test_the_service_adjusts_a_family_on_the_deciding_p(client: TestClient) -> None:
    experiment = SEEDS.model_dump(mode="json")
    assert client.post("/experiments", json=experiment).status_code in (200, 201)
    producer = {"name": "t", "version": "0", "run_id": "r"}
    rows = [
        {
            "unit": {"seed": str(i), "arm": arm},
            "measures": {"a": 1.2 + 0.01 * i, "b": 1.0},
            "covariates": {},
            "producer": producer,
        }
        for arm in "xyz"
        for i in range(6)
    ]
    answer = client.post(f"/experiments/{SEEDS.name}/results", json={"rows": rows})
    assert answer.status_code == 200, answer.text
    for name in "xyz":
        claim = {
            "name": name,
            "kind": "contrast",
            "experiment": SEEDS.name,
            "measures": ["a", "b"],
            "direction": "greater",
            "where": {"arm": name},
            "family": "three",
            "n_boot": 1000,
            # one test at alpha: 6 pairs' exact sign-flip p (2/64) cannot reach the
            # open-ended default's first look, 6 alpha / pi^2 (docs/sequential.md)
            "sequential": {"looks": 1},
        }
        answer = client.post("/claims", json=claim)
        assert answer.status_code == 200, answer.text
    board = client.get("/verdicts").json()["verdicts"]
    assert [v["verdict"] for v in board] == ["pass"] * 3
    for verdict in board:
        assert verdict["decision_p"] == {"p": 0.03125, "test": "sign_flip"}
        family = verdict["family"]
        assert family["p_adjusted"] == pytest.approx(0.09375) and family["verdict"] == "fail"
        assert family["m"] == 3 and family["members"] == ["x", "y", "z"]
