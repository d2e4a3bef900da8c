"""Claims through a real server: every kind, determinism, versions, staleness, guards."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from gate_service.db.engine import Database
from gate_service.db.store_util import utcnow
from producers.client import GateClient
from producers.runner import run_producer
from producers.synthetic import DIVERSITY, DIVERSITY_UNCONTROLLED, PAIRWISE, SAMEBODY
from tests.utils.server import LiveServer, start_server

PLANTED = {
    "pairwise": {"n_bodies": 10, "seeds": 2, "source_sd": 0.5, "distance_slope": -0.6},
    "diversity": {"diversity_effect": 0.6, "heldouts": 8, "seeds": 2},
    "samebody": {"seeds": 10},
}

CLAIMS: dict[str, dict[str, Any]] = {
    "beats_baseline": {
        "name": "distance-beats-target-prior", "kind": "beats_baseline", "experiment": PAIRWISE,
        "outcome": "transfer_gain", "predictor": {"covariate": "distance", "sign": -1},
        "baselines": ["target_prior", "scratch_only", "class_bit"], "metric": "spearman",
        "bootstrap": {"scheme": "cluster", "keys": ["target"]}, "n_boot": 1000,
        "scheme_exception": "the tests read the synthetic pairs with this scheme on purpose",
    },
    "association": {
        "name": "pairwise-law-distance", "kind": "association", "experiment": PAIRWISE,
        "outcome": "transfer_gain", "x": {"covariate": "distance"}, "metric": "spearman",
        "direction": "negative", "bootstrap": {"scheme": "crossed", "keys": ["source", "target"]},
        "n_boot": 1000, "scheme_exception": "the tests read the synthetic pairs with this scheme on purpose",
    },
    "contrast": {
        "name": "diversity-helps-at-fixed-budget", "kind": "contrast", "experiment": DIVERSITY,
        "outcome": "success_fewshot", "factor": "k", "levels": [6, 1], "paired_by": ["heldout"],
        "direction": "greater", "volume_control": {"budget": "total_episodes"}, "n_boot": 1000,
    },
    "contrast_measures": {
        "name": "same-body-beats-cross-body", "kind": "contrast", "experiment": SAMEBODY,
        "measures": ["gain_same", "gain_cross"], "direction": "greater", "n_boot": 1000,
    },
    "flatness": {
        "name": "diversity-scaling-law", "kind": "flatness", "experiment": DIVERSITY_UNCONTROLLED,
        "outcome": "success_fewshot", "x": "k", "curve_by": "heldout", "n_boot": 1000,
    },
    "overdispersion": {
        "name": "sources-differ-beyond-noise", "kind": "overdispersion", "experiment": PAIRWISE,
        "outcome": "success_transfer", "group_by": "target",
    },
    "variance_components": {
        "name": "transfer-gain-variance", "kind": "variance_components", "experiment": PAIRWISE,
        "outcome": "transfer_gain", "factors": ["target", "source"],
    },
}


@pytest.fixture
def populated(live_server: LiveServer, tmp_path: Path) -> Iterator[LiveServer]:
    plan = tmp_path / "planted.json"
    plan.write_text(json.dumps(PLANTED))
    with GateClient(live_server.url) as client:
        run_producer("synthetic", str(plan), client, workers=0, progress=False)
    yield live_server


def post(server: LiveServer, claim: dict[str, Any]) -> httpx.Response:
    return httpx.post(f"{server.url}/claims", json=claim, timeout=300)


@pytest.mark.slow  # a server and a producer run per kind: ~50 s for the 14
@pytest.mark.parametrize("kind", sorted(CLAIMS))
def test_every_kind_returns_a_verdict(populated: LiveServer, kind: str) -> None:
    answer = post(populated, CLAIMS[kind])
    assert answer.status_code == 200, answer.text
    verdict = answer.json()
    assert verdict["claim"] == CLAIMS[kind]["name"] and verdict["claim_version"] == 1
    assert verdict["kind"] == CLAIMS[kind]["kind"]
    assert verdict["verdict"] in {"pass", "fail", "inconclusive", "descriptive"}
    assert verdict["reason"] and verdict["spec_hash"].startswith("sha256:")
    assert verdict["data_hash"].startswith("sha256:") and verdict["stale"] is False
    expected = {
        "association": "pass",  # planted negative distance slope
        "contrast": "pass",  # planted diversity effect at fixed volume
        "contrast_measures": "pass",  # planted same-body advantage
        "overdispersion": "pass",  # planted source effects
        "variance_components": "descriptive",
    }
    if kind in expected:
        assert verdict["verdict"] == expected[kind], verdict["reason"]
    if kind == "contrast_measures":
        assert set(verdict["tests"]) >= {"t", "sign_flip"}
    if kind == "overdispersion":
        assert set(verdict["tests"]["overdispersion"]) >= {"chi2", "df", "ratio", "p", "per_group"}


def test_same_data_and_spec_give_the_same_bytes(populated: LiveServer) -> None:
    claim = CLAIMS["association"]
    first = post(populated, claim)
    again = post(populated, claim)
    evaluated = httpx.post(f"{populated.url}/claims/{claim['name']}/evaluate", timeout=300)
    assert first.content == again.content == evaluated.content
    listed = httpx.get(f"{populated.url}/verdicts").json()["verdicts"]
    assert listed == [first.json()]


def test_a_changed_spec_is_a_new_version(populated: LiveServer) -> None:
    claim = CLAIMS["association"]
    post(populated, claim)
    changed = post(populated, {**claim, "n_boot": 500})
    assert changed.json()["claim_version"] == 2
    info = httpx.get(f"{populated.url}/claims/{claim['name']}").json()
    assert info["version"] == 2 and info["spec"]["n_boot"] == 500
    assert [c["name"] for c in httpx.get(f"{populated.url}/claims").json()] == [claim["name"]]


def test_new_rows_make_a_verdict_stale_until_reevaluated(populated: LiveServer) -> None:
    claim = CLAIMS["contrast_measures"]
    before = post(populated, claim).json()
    row = {"unit": {"seed": "99"}, "measures": {"gain_same": 0.5, "gain_cross": 0.1}}
    httpx.post(f"{populated.url}/experiments/{SAMEBODY}/results", json={"rows": [row]}).raise_for_status()
    board = httpx.get(f"{populated.url}/verdicts").json()
    assert board["verdicts"][0]["stale"] is True and board["summary"]["stale"] == 1
    after = httpx.post(f"{populated.url}/claims/{claim['name']}/evaluate", timeout=300).json()
    assert after["stale"] is False and after["n_units"] == before["n_units"] + 1
    assert after["data_hash"] != before["data_hash"]


def test_changing_an_entity_makes_a_verdict_stale(populated: LiveServer) -> None:
    post(populated, CLAIMS["association"])
    body = httpx.get(f"{populated.url}/entities/synthetic_body").json()[0]
    httpx.put(
        f"{populated.url}/entities/synthetic_body/{body['name']}",
        params={"force": "true"},
        json={"attributes": {**body["attributes"], "class": "other"}},
    ).raise_for_status()
    assert httpx.get(f"{populated.url}/verdicts").json()["verdicts"][0]["stale"] is True


def test_preregistration(live_server: LiveServer) -> None:
    from producers.synthetic import EXPERIMENTS

    samebody = next(e for e in EXPERIMENTS if e.name == SAMEBODY)
    httpx.post(f"{live_server.url}/experiments", json=samebody.model_dump(mode="json")).raise_for_status()
    claim = {**CLAIMS["contrast_measures"], "preregister": True}
    registered = post(live_server, claim)
    assert registered.status_code == 201 and registered.json()["preregistered"] is True
    assert httpx.get(f"{live_server.url}/verdicts").json()["summary"]["unevaluated"] == [claim["name"]]
    rows = [{"unit": {"seed": str(i)}, "measures": {"gain_same": 0.1 + i / 100, "gain_cross": 0.05}}
            for i in range(8)]
    httpx.post(f"{live_server.url}/experiments/{SAMEBODY}/results", json={"rows": rows}).raise_for_status()
    verdict = httpx.post(f"{live_server.url}/claims/{claim['name']}/evaluate", timeout=300).json()
    assert verdict["preregistered"] is True and verdict["claim_version"] == 1
    # re-running the same claim file later judges the preregistered claim, it does not refuse it
    again = post(live_server, claim)
    evaluated = httpx.post(f"{live_server.url}/claims/{claim['name']}/evaluate", timeout=300)
    assert again.status_code == 200, again.text
    assert again.content == evaluated.content and again.json() == verdict
    late = post(live_server, {**claim, "name": "too-late", "preregister": True})
    assert late.status_code == 422 and "preregister" in late.json()["detail"]


def test_guards_refuse_with_422_and_store_nothing(populated: LiveServer) -> None:
    confounded = {**CLAIMS["contrast"], "name": "confounded"}
    del confounded["volume_control"]
    answer = post(populated, confounded)
    assert answer.status_code == 422 and "volume" in answer.text
    assert httpx.get(f"{populated.url}/claims/confounded").status_code == 404
    unequal = {**CLAIMS["contrast"], "name": "unequal", "experiment": DIVERSITY_UNCONTROLLED}
    answer = post(populated, unequal)
    assert answer.status_code == 422 and "budget" in answer.text
    assert httpx.get(f"{populated.url}/claims/unequal").status_code == 404
    unknown = post(populated, {**CLAIMS["association"], "outcome": "no_such_measure"})
    assert unknown.status_code == 422 and "no_such_measure" in answer.text + unknown.text
    assert httpx.get(f"{populated.url}/claims").json() == []


def test_malformed_claims(populated: LiveServer) -> None:
    missing_kind = {k: v for k, v in CLAIMS["association"].items() if k != "kind"}
    assert post(populated, missing_kind).status_code == 422
    bad = post(populated, {**CLAIMS["association"], "direction": "up"})
    assert bad.status_code == 422
    assert any("direction" in e["loc"] for e in bad.json()["detail"])
    assert post(populated, {**CLAIMS["association"], "experiment": "nope.v1"}).status_code == 404


def test_family_adjusted_p_values(populated: LiveServer) -> None:
    family = {"family": "paper", "family_correction": "holm"}
    post(populated, {**CLAIMS["association"], **family})
    verdict = post(populated, {**CLAIMS["contrast_measures"], **family}).json()
    assert verdict["family"]["members"] == sorted(
        [CLAIMS["association"]["name"], CLAIMS["contrast_measures"]["name"]]
    )
    assert verdict["family"]["p_adjusted"] >= verdict["family"]["p_raw"]
    board = httpx.get(f"{populated.url}/verdicts").json()["verdicts"]
    assert all(v["family"]["correction"] == "holm" for v in board)


def test_claims_need_the_admin_role(database: Database, tmp_path: Path) -> None:
    from gate_service.db import tokens

    with database.session() as session:
        producer = tokens.create(session, "producer")
    server = start_server(database.url, tmp_path / "log")
    try:
        with server.client(producer) as client:
            assert client.post("/claims", json=CLAIMS["association"]).status_code == 403
            assert client.get("/verdicts").status_code == 200
    finally:
        server.stop()


def test_the_claim_store_returns_domain_objects(database: Database) -> None:
    import ast
    import dataclasses

    from gate_service.db import claims as claim_store
    from gate_service.db import experiments, models
    from gate_service.verdicts import service
    from producers.synthetic import EXPERIMENTS
    from schemas import ContrastClaim

    spec = ContrastClaim.model_validate({**CLAIMS["contrast_measures"], "experiment": SAMEBODY})
    with database.session() as session:
        experiments.register(session, next(e for e in EXPERIMENTS if e.name == SAMEBODY))
        session.commit()
        stored = claim_store.store(session, spec, spec_hash="h", preregistered=True, now=utcnow())
        verdict = claim_store.add_verdict(session, stored.id, "{}", "d", "s", utcnow())
        session.commit()
        found = claim_store.latest(session, spec.name)
        listed = claim_store.latest_versions(session)
        latest = claim_store.latest_verdict(session, stored.id)
    for value in (stored, verdict, found, *listed, latest):
        assert dataclasses.is_dataclass(value) and not isinstance(value, models.Base)
        with pytest.raises(dataclasses.FrozenInstanceError):
            value.id = 0  # type: ignore[misc,union-attr]
    assert found == stored and listed == [stored] and latest == verdict
    assert stored.spec == spec and stored.version == 1
    # the service reaches the database only through the store's functions
    source = Path(service.__file__).read_text()
    modules = {n.module for n in ast.walk(ast.parse(source)) if isinstance(n, ast.ImportFrom)}
    assert not {m for m in modules if m and m.endswith("models")}
    assert "ClaimRow" not in source and "VerdictRow" not in source
