"""``GET /claims/{name}/verdicts`` (history) and the filters of ``GET /verdicts``, on
SQLite and PostgreSQL; staleness as the pages show it."""

from __future__ import annotations

import html
import json
import re
from typing import Any

import httpx
from fastapi.testclient import TestClient
from sqlalchemy import select

from gate_service.db import claims as claim_store
from gate_service.db.claims import StoredClaim, StoredVerdict
from gate_service.db.engine import Database
from gate_service.db.models import VerdictRow
from producers.synthetic import DIVERSITY, PAIRWISE, SAMEBODY
from tests.web.data import CLAIMS, claim, load_synthetic

HTML = {"accept": "text/html"}
FAST = ("pairwise-law-distance", "closer-transfers-worse", "same-body-beats-cross-body")


def _post(client: httpx.Client, spec: dict[str, Any]) -> dict[str, Any]:
    answer = client.post("/claims", json=spec)
    assert answer.status_code == 200, answer.text
    body: dict[str, Any] = answer.json()
    return body


def _one_more_samebody_seed(client: httpx.Client) -> None:
    row = client.get(f"/experiments/{SAMEBODY}/results", params={"limit": 1}).json()["rows"][0]
    row["unit"] = {"seed": "99"}
    answer = client.post(f"/experiments/{SAMEBODY}/results", json={"rows": [row]})
    assert answer.json()["inserted"] == 1


def test_verdicts_carry_experiment_and_hypothesis_and_filter_by_them(
    client: TestClient,
) -> None:
    load_synthetic(client)
    posted = {name: _post(client, claim(name)) for name in FAST}
    for name, verdict in posted.items():
        assert verdict["experiment"] == CLAIMS[name]["experiment"]
        assert verdict["hypothesis"] == CLAIMS[name].get("hypothesis", "")
    everything = client.get("/verdicts").json()
    assert [v["claim"] for v in everything["verdicts"]] == sorted(FAST)

    def names(**query: str) -> list[str]:
        answer = client.get("/verdicts", params=query)
        assert answer.status_code == 200, answer.text
        body = answer.json()
        counted = sum(body["summary"][k] for k in ("pass", "fail", "inconclusive", "descriptive"))
        assert counted == len(body["verdicts"])  # the summary counts what is returned
        return [v["claim"] for v in body["verdicts"]]

    assert names(experiment=PAIRWISE) == ["closer-transfers-worse", "pairwise-law-distance"]
    assert names(experiment=DIVERSITY) == []
    assert names(verdict="fail") == ["closer-transfers-worse"]
    assert names(verdict="pass", experiment=PAIRWISE) == ["pairwise-law-distance"]
    assert names(stale="true") == []
    assert names(stale="false") == sorted(FAST)

    unknown = client.get("/verdicts", params={"verdict": "pass", "colour": "red"})
    assert unknown.status_code == 422
    (error,) = unknown.json()["detail"]
    assert error["loc"] == ["query", "colour"] and "colour" in error["msg"]
    bad = client.get("/verdicts", params={"verdict": "maybe"})
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == ["query", "verdict"]
    assert client.get("/claims/pairwise-law-distance/verdicts?x=1").status_code == 422


def test_history_is_every_evaluation_newest_first_with_version_data_and_staleness(
    client: TestClient,
) -> None:
    load_synthetic(client)
    name = "same-body-beats-cross-body"
    first = _post(client, claim(name))
    _one_more_samebody_seed(client)
    (stale,) = client.get("/verdicts", params={"stale": "true"}).json()["verdicts"]
    assert stale["claim"] == name

    # the pages say so: the dashboard's stale filter, the claim page's note
    assert f'data-claim="{name}"' in client.get("/?stale=true", headers=HTML).text
    page = client.get(f"/claims/{name}", headers=HTML).text
    assert "the data changed since this verdict" in page and "bootstrap.svg" not in page
    # the command that re-evaluates it: open mode needs no token (and shows no button,
    # which is only for a signed-in admin token: tests/web/test_auth_pages.py)
    command = f"curl -X POST http://testserver/claims/{name}/evaluate"
    assert f'<pre id="reevaluate-command">{command}</pre>' in page
    assert 'id="reevaluate"' not in page
    note = client.get(f"/claims/{name}/bootstrap.svg")
    assert note.headers["content-type"] == "image/svg+xml" and "data changed" in note.text

    second = client.post(f"/claims/{name}/evaluate").json()
    assert second["data_hash"] != first["data_hash"]
    third = _post(client, claim(name, n_boot=500))  # a changed spec: version 2
    assert third["claim_version"] == 2

    answer = client.get(f"/claims/{name}/verdicts")
    assert answer.status_code == 200
    entries = answer.json()
    assert [v["claim_version"] for v in entries] == [2, 1, 1]
    assert [v["data_hash"] for v in entries] == [
        third["data_hash"],
        second["data_hash"],
        first["data_hash"],
    ]
    assert [v["stale"] for v in entries] == [False, False, True]
    assert [v["evaluated_at"] for v in entries] == sorted(
        (v["evaluated_at"] for v in entries), reverse=True
    )
    assert all(v["experiment"] == SAMEBODY for v in entries)
    assert client.get("/verdicts", params={"stale": "true"}).json()["verdicts"] == []

    html = client.get(f"/claims/{name}", headers=HTML).text
    history = html[html.index('id="history"') :]
    assert history.count("<tr><td>") == 3 and history.count('class="flag stale"') == 1

    missing = client.get("/claims/nothing-here/verdicts")
    assert missing.status_code == 404 and "nothing-here" in missing.json()["detail"]


def test_a_verdict_stored_before_the_identity_fields_gets_them_from_its_claim(
    client: TestClient, database: Database
) -> None:
    load_synthetic(client)
    name = "pairwise-law-distance"
    _post(client, claim(name))
    with database.session() as session:
        row = session.scalars(select(VerdictRow)).one()
        body = json.loads(row.body)
        del body["experiment"], body["hypothesis"]
        row.body = json.dumps(body)
        session.commit()
    (served,) = client.get("/verdicts").json()["verdicts"]
    (kept,) = client.get(f"/claims/{name}/verdicts").json()
    for verdict in (served, kept):
        assert verdict["experiment"] == PAIRWISE
        assert verdict["hypothesis"] == CLAIMS[name]["hypothesis"]
    assert client.get("/verdicts", params={"experiment": PAIRWISE}).json()["verdicts"]


def test_the_store_hands_back_domain_objects_newest_first(
    client: TestClient, database: Database
) -> None:
    load_synthetic(client)
    name = "same-body-beats-cross-body"
    _post(client, claim(name))
    _post(client, claim(name, n_boot=500))
    with database.session() as session:
        entries = claim_store.verdict_history(session, name)
        assert claim_store.verdict_history(session, "unknown") == []
    assert [(type(c), type(v)) for c, v in entries] == [(StoredClaim, StoredVerdict)] * 2
    assert [c.version for c, _ in entries] == [2, 1]
    assert entries[0][1].id > entries[1][1].id
    assert all(json.loads(v.body)["claim_version"] == c.version for c, v in entries)


def test_a_preregistered_claim_is_listed_unevaluated(client: TestClient) -> None:
    spec = {
        "name": "synthetic.later.v1",
        "unit_keys": ["seed"],
        "measures": {"gain_same": {"type": "real"}, "gain_cross": {"type": "real"}},
    }
    assert client.post("/experiments", json=spec).status_code == 201
    waiting = {
        **claim("same-body-beats-cross-body"),
        "name": "later-same-body",
        "experiment": "synthetic.later.v1",
        "preregister": True,
    }
    assert client.post("/claims", json=waiting).status_code == 201
    assert client.get("/claims/later-same-body/verdicts").json() == []
    summary = client.get("/verdicts").json()["summary"]
    assert summary["unevaluated"] == ["later-same-body"]
    only = client.get("/verdicts", params={"experiment": "synthetic.later.v1"}).json()
    assert only["summary"]["unevaluated"] == ["later-same-body"]
    assert client.get("/verdicts", params={"verdict": "pass"}).json()["summary"]["unevaluated"] == []
    dashboard = client.get("/", headers=HTML).text
    assert 'data-count="unevaluated">\n    <div class="n">1</div>' in dashboard
    assert 'href="/claims/later-same-body"' in dashboard
    page = client.get("/claims/later-same-body", headers=HTML)
    assert page.status_code == 200 and "badge unevaluated" in page.text
    assert "Not evaluated yet." in page.text and "preregister: true" in page.text
    experiment = client.get("/experiments/synthetic.later.v1", headers=HTML).text
    assert "No rows yet." in experiment and 'href="/claims/later-same-body"' in experiment


def test_a_refused_claim_has_a_page_with_its_reason_and_spec(client: TestClient) -> None:
    load_synthetic(client)
    name = "diversity-helps-at-fixed-budget"
    confounded = {k: v for k, v in claim(name).items() if k != "volume_control"}
    answer = client.post("/claims", json=confounded)
    assert answer.status_code == 422  # the answer is the refusal, as before
    reason = answer.json()["detail"]
    assert isinstance(reason, str) and "volume" in reason
    assert client.get(f"/claims/{name}").status_code == 404  # no claim version is stored
    assert client.get("/verdicts").json()["verdicts"] == []

    page = client.get(f"/claims/{name}", headers=HTML)
    assert page.status_code == 200 and 'data-verdict="refused"' in page.text
    shown = re.search(r'<div class="reason fail" id="refusal-reason">(.*?)</div>', page.text, re.S)
    assert shown is not None and html.unescape(shown.group(1)) == f"<strong>refused</strong> · {reason}"
    spec = html.unescape(page.text[page.text.index('<pre id="spec">') :])
    assert "kind: contrast" in spec and "factor: k" in spec and "volume_control" not in spec
    dashboard = client.get("/", headers=HTML).text
    listed = dashboard[dashboard.index('id="refused"') :]
    assert f'<a href="/claims/{name}">{name}</a>' in listed
    assert client.get("/claims/never-posted", headers=HTML).status_code == 404

    # fixed and posted again: the claim's own page, and the refused list forgets it
    assert _post(client, claim(name))["verdict"] in ("pass", "fail", "inconclusive")
    page = client.get(f"/claims/{name}", headers=HTML).text
    assert 'id="refusal-reason"' not in page and 'id="reason"' in page
    assert 'id="refused"' not in client.get("/", headers=HTML).text
    # a later refused post of the same name: its page says so above the standing version
    assert client.post("/claims", json=confounded).status_code == 422
    page = client.get(f"/claims/{name}", headers=HTML).text
    assert "the latest post was refused" in page and "version 1 below stands" in page
