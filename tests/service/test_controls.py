"""The positive-control precondition (``requires: [{control: NAME}]``, paper 4.6): a fail
reads inconclusive until the control's latest verdict on current data is pass; a pass is
unaffected. Through the service (SQLite and PostgreSQL): a control that passed, failed,
went stale, was never registered, never evaluated, or was itself refused; and what
``/verdicts``, ``POST /claims``, the dashboard page and ``gate check`` show."""

from __future__ import annotations

from typing import Any

import pytest
from fastapi.testclient import TestClient
from pydantic import ValidationError

from gate_service.cli.check import posting_order
from gate_service.verdicts.controls import apply_controls, as_evaluated, status_of
from schemas import ClaimEnvelope, ClaimSpec, Verdict
from schemas.verdicts import FamilyAdjustment

PRODUCER = {"name": "t", "version": "0", "run_id": "r"}
#: per-seed differences a - b of each arm: clearly positive, or centred on 0
ARMS = {
    "good": [0.20, 0.25, 0.30, 0.22, 0.28, 0.26, 0.24, 0.21],
    "flat": [0.10, -0.10, 0.05, -0.05, 0.08, -0.08, 0.02, -0.02],
}


def _experiment(client: TestClient, name: str) -> None:
    spec = {
        "name": name,
        "description": "paired measures per seed and arm",
        "unit_keys": ["seed", "arm"],
        "measures": {"a": {"type": "real"}, "b": {"type": "real"}},
    }
    assert client.post("/experiments", json=spec).status_code in (200, 201)


def _rows(
    client: TestClient, experiment: str, arm: str, differences: list[float], start: int = 0
) -> None:
    rows = [
        {
            "unit": {"seed": str(start + i), "arm": arm},
            "measures": {"a": 1.0 + d, "b": 1.0},
            "covariates": {},
            "producer": PRODUCER,
        }
        for i, d in enumerate(differences)
    ]
    answer = client.post(f"/experiments/{experiment}/results", json={"rows": rows})
    assert answer.status_code == 200, answer.text


def _claim(name: str, experiment: str, arm: str, **fields: Any) -> dict[str, Any]:
    return {
        "name": name,
        "kind": "contrast",
        "experiment": experiment,
        "measures": ["a", "b"],
        "direction": "greater",
        "where": {"arm": arm},
        "n_boot": 1000,
        **fields,
    }


def _post(client: TestClient, claim: dict[str, Any]) -> dict[str, Any]:
    answer = client.post("/claims", json=claim)
    assert answer.status_code == 200, answer.text
    body: dict[str, Any] = answer.json()
    return body


def _board(client: TestClient) -> dict[str, dict[str, Any]]:
    answer = client.get("/verdicts")
    assert answer.status_code == 200, answer.text
    return {v["claim"]: v for v in answer.json()["verdicts"]}


def _requiring(control: str) -> dict[str, Any]:
    return {"requires": [{"control": control}]}


@pytest.fixture
def loaded(client: TestClient) -> TestClient:
    """ctl.v1: the controls' data (arms good and flat); neg.v1: the claims' (the same)."""
    for experiment in ("ctl.v1", "neg.v1"):
        _experiment(client, experiment)
        for arm, differences in ARMS.items():
            _rows(client, experiment, arm, differences)
    return client


def test_a_control_that_passed_leaves_the_fail_a_fail(loaded: TestClient) -> None:
    control = _post(loaded, _claim("ctl-good", "ctl.v1", "good"))
    assert control["verdict"] == "pass"
    negative = _post(loaded, _claim("neg", "neg.v1", "flat", **_requiring("ctl-good")))
    assert negative["verdict"] == "fail"
    assert negative["control"]["met"] is True and negative["control"]["verdict"] == "fail"
    assert negative["control"]["controls"] == [
        {"claim": "ctl-good", "verdict": "pass", "stale": False, "passed": True,
         "status": "pass"}
    ]
    assert _board(loaded)["neg"]["verdict"] == "fail"


def test_a_control_that_failed_makes_a_fail_inconclusive_and_leaves_a_pass(
    loaded: TestClient,
) -> None:
    control = _post(loaded, _claim("ctl-flat", "ctl.v1", "flat"))
    assert control["verdict"] == "fail"
    alone = _post(loaded, _claim("neg-alone", "neg.v1", "flat"))
    negative = _post(loaded, _claim("neg", "neg.v1", "flat", **_requiring("ctl-flat")))
    assert alone["verdict"] == "fail"
    assert negative["verdict"] == "inconclusive"
    assert negative["reason"].startswith(
        "the assay's positive control ctl-flat has not passed (its verdict: fail)"
    )
    assert negative["reason"].endswith(f"as evaluated: {alone['reason']}")
    assert negative["control"]["met"] is False
    assert (negative["control"]["verdict"], negative["control"]["reason"]) == (
        "fail",
        alone["reason"],
    )
    # the evaluation itself is unchanged: estimate, interval, tests
    for field in ("estimate", "ci", "tests", "n_units", "data_hash"):
        assert negative[field] == alone[field]
    positive = _post(loaded, _claim("pos", "neg.v1", "good", **_requiring("ctl-flat")))
    assert positive["verdict"] == "pass" and positive["control"]["met"] is False
    board = loaded.get("/verdicts").json()
    shown = {v["claim"]: v for v in board["verdicts"]}
    assert (shown["neg"]["verdict"], shown["pos"]["verdict"]) == ("inconclusive", "pass")
    assert board["summary"]["inconclusive"] == 1 and board["summary"]["fail"] == 2
    filtered = loaded.get("/verdicts", params={"verdict": "inconclusive"}).json()
    assert [v["claim"] for v in filtered["verdicts"]] == ["neg"]
    # the history is the stored evaluation, without the moment's overlays
    history = loaded.get("/claims/neg/verdicts").json()
    assert history[0]["verdict"] == "fail" and history[0]["control"] is None


def test_a_stale_control_has_not_passed_until_it_is_evaluated_again(loaded: TestClient) -> None:
    assert _post(loaded, _claim("ctl-good", "ctl.v1", "good"))["verdict"] == "pass"
    assert _post(loaded, _claim("neg", "neg.v1", "flat", **_requiring("ctl-good")))[
        "verdict"
    ] == "fail"
    # the control's data change (two more seeds of its arm); its verdict is now stale
    _rows(loaded, "ctl.v1", "good", [0.3, 0.3], start=8)
    board = _board(loaded)
    assert board["ctl-good"]["stale"] is True
    assert board["neg"]["verdict"] == "inconclusive"
    assert board["neg"]["reason"].startswith(
        "the assay's positive control ctl-good has not passed "
        "(its verdict: pass, on data that have changed since)"
    )
    assert board["neg"]["control"]["controls"][0]["stale"] is True
    # the claim's own data have not changed: re-evaluating it serves the stored verdict,
    # with the control as it stands now
    again = loaded.post("/claims/neg/evaluate").json()
    assert again["verdict"] == "inconclusive" and again["stale"] is False
    # the control evaluated on its current data passes again: the fail is a fail again
    assert loaded.post("/claims/ctl-good/evaluate").json()["verdict"] == "pass"
    assert _board(loaded)["neg"]["verdict"] == "fail"


def test_a_missing_control_has_not_passed(loaded: TestClient) -> None:
    negative = _post(loaded, _claim("neg", "neg.v1", "flat", **_requiring("no-such-claim")))
    assert negative["verdict"] == "inconclusive"
    assert "control no-such-claim has not passed (its verdict: none: not registered)" in (
        negative["reason"]
    )
    # a control registered before its data exist (preregistered) has no verdict yet
    _experiment(loaded, "later.v1")
    registered = loaded.post("/claims", json=_claim("ctl-later", "later.v1", "good",
                                                     preregister=True))
    assert registered.status_code == 201 and "verdict" not in registered.json()
    waiting = _post(loaded, _claim("neg2", "neg.v1", "flat", **_requiring("ctl-later")))
    assert waiting["verdict"] == "inconclusive"
    assert "(its verdict: none: never evaluated)" in waiting["reason"]
    # once its data exist and it passes, the negative's fail stands
    _rows(loaded, "later.v1", "good", ARMS["good"])
    assert loaded.post("/claims/ctl-later/evaluate").json()["verdict"] == "pass"
    assert _board(loaded)["neg2"]["verdict"] == "fail"


def test_a_refused_control_has_not_passed(loaded: TestClient) -> None:
    # refused at registration (422: morphology_varies needs a target key): nothing stored
    refused = loaded.post(
        "/claims", json=_claim("ctl-refused", "ctl.v1", "good", requires=["morphology_varies"])
    )
    assert refused.status_code == 422, refused.text
    negative = _post(loaded, _claim("neg", "neg.v1", "flat", **_requiring("ctl-refused")))
    assert negative["verdict"] == "inconclusive"
    assert "(its verdict: none: not registered)" in negative["reason"]
    # refused by a guard at evaluation: an inconclusive control (two units, too few)
    _rows(loaded, "ctl.v1", "tiny", [0.3, 0.3])
    guarded = _post(loaded, _claim("ctl-tiny", "ctl.v1", "tiny"))
    assert guarded["verdict"] == "inconclusive", guarded["reason"]
    second = _post(loaded, _claim("neg2", "neg.v1", "flat", **_requiring("ctl-tiny")))
    assert second["verdict"] == "inconclusive"
    assert "control ctl-tiny has not passed (its verdict: inconclusive)" in second["reason"]


def test_several_controls_must_all_pass(loaded: TestClient) -> None:
    _post(loaded, _claim("ctl-good", "ctl.v1", "good"))
    _post(loaded, _claim("ctl-flat", "ctl.v1", "flat"))
    both = {"requires": [{"control": "ctl-good"}, {"control": "ctl-flat"}]}
    negative = _post(loaded, _claim("neg", "neg.v1", "flat", **both))
    assert negative["verdict"] == "inconclusive"
    assert negative["reason"].startswith(
        "the assay's positive control ctl-flat has not passed (its verdict: fail)"
    )
    assert [c["passed"] for c in negative["control"]["controls"]] == [True, False]


def test_the_dashboard_page_says_the_control_has_not_passed(loaded: TestClient) -> None:
    _post(loaded, _claim("ctl-flat", "ctl.v1", "flat"))
    _post(loaded, _claim("neg", "neg.v1", "flat", **_requiring("ctl-flat")))
    html = loaded.get("/", headers={"accept": "text/html"}).text
    row = html[html.index('<tr data-claim="neg"') :]
    row = row[: row.index("</tr>")]
    assert 'data-verdict="inconclusive"' in row and "control not passed: fail alone" in row
    page = loaded.get("/claims/neg", headers={"accept": "text/html"}).text
    assert "the assay&#39;s positive control ctl-flat has not passed" in page
    assert 'id="controls"' in page and "not passed: a fail reads inconclusive" in page


# ---------------------------------------------------------------- the spec and the overlay


def _spec(**fields: Any) -> ClaimSpec:
    body = {"name": "a", "kind": "contrast", "experiment": "e", "measures": ["x", "y"], **fields}
    return ClaimEnvelope.model_validate({"claim": body}).claim


def test_the_spec_names_other_claims_once() -> None:
    spec = _spec(requires=["morphology_varies", {"control": "c"}])
    assert "morphology_varies" in spec.requires
    with pytest.raises(ValidationError, match="names itself as its positive control"):
        _spec(requires=[{"control": "a"}])
    with pytest.raises(ValidationError, match="a control is named twice"):
        _spec(requires=[{"control": "c"}, {"control": "c"}])
    with pytest.raises(ValidationError):
        _spec(requires=[{"control": "Not A Name"}])


def _verdict(outcome: str, family: str | None = None) -> Verdict:
    adjustment = None
    if family is not None:
        adjustment = FamilyAdjustment(
            name="f", correction="holm", members=("a",), p_raw=0.04, p_adjusted=0.08,
            verdict=family,  # type: ignore[arg-type]
        )
    return Verdict(
        claim="a", claim_version=1, kind="contrast",
        verdict=outcome,  # type: ignore[arg-type]
        reason="own reason", family=adjustment, spec_hash="h", data_hash="d",
        gate_version="0", evaluated_at="t",
    )


def test_the_overlay_turns_only_a_fail_and_comes_off_again() -> None:
    spec = _spec(requires=[{"control": "c"}])
    failed = {"c": status_of("c", registered=True, verdict="fail", stale=False)}
    for outcome in ("pass", "inconclusive", "descriptive"):
        assert apply_controls(_verdict(outcome), spec, failed).verdict == outcome
    shown = apply_controls(_verdict("fail"), spec, failed)
    assert shown.verdict == "inconclusive" and shown.control is not None
    assert as_evaluated(shown) == _verdict("fail")
    # a pass that its family adjusted to fail is judged by the family verdict: it too
    adjusted = apply_controls(_verdict("pass", family="fail"), spec, failed)
    assert adjusted.verdict == "pass"
    assert adjusted.family is not None and adjusted.family.verdict == "inconclusive"
    # a claim naming no control is untouched
    assert apply_controls(_verdict("fail"), _spec(), failed) == _verdict("fail")


def test_gate_check_posts_a_control_before_the_claims_that_name_it() -> None:
    claims = [
        {"name": "n1", "requires": [{"control": "c2"}]},
        {"name": "other"},
        {"name": "c1"},
        {"name": "c2", "requires": [{"control": "c1"}]},
        {"name": "n2", "requires": ["morphology_varies", {"control": "elsewhere"}]},
    ]
    assert [c["name"] for c in posting_order(claims)] == ["c1", "c2", "n1", "other", "n2"]
    cycle = [{"name": "a", "requires": [{"control": "b"}]},
             {"name": "b", "requires": [{"control": "a"}]}]
    assert [c["name"] for c in posting_order(cycle)] == ["b", "a"]
