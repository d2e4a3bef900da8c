"""Experiments (idempotent registration) and entities (upsert, referenced-entity rule)."""

from __future__ import annotations

import httpx

from tests.utils.factories import PAIRWISE, row

EXP = PAIRWISE["name"]


def test_register_is_idempotent_and_a_changed_spec_is_409(api: httpx.Client) -> None:
    first = api.post("/experiments", json=PAIRWISE)
    assert first.status_code == 201
    again = api.post("/experiments", json=PAIRWISE)
    assert again.status_code == 200 and again.json()["spec_hash"] == first.json()["spec_hash"]
    changed = {**PAIRWISE, "description": "something else"}
    clash = api.post("/experiments", json=changed)
    assert clash.status_code == 409 and ".v2" in clash.json()["detail"]
    assert api.get(f"/experiments/{EXP}").json()["spec"]["description"] == PAIRWISE["description"]
    assert [e["spec"]["name"] for e in api.get("/experiments").json()] == [EXP]


def test_declared_measure_order_is_kept(api: httpx.Client) -> None:
    api.post("/experiments", json=PAIRWISE)
    spec = api.get(f"/experiments/{EXP}").json()["spec"]
    assert list(spec["measures"]) == list(PAIRWISE["measures"])


def test_invalid_spec_is_422_naming_the_field_and_stores_nothing(api: httpx.Client) -> None:
    bad = {**PAIRWISE, "measures": {"p": {"type": "proportion", "trials": "missing"}}}
    answer = api.post("/experiments", json=bad)
    assert answer.status_code == 422 and "trials" in answer.text
    bad_name = {**PAIRWISE, "name": "Has Spaces"}
    answer = api.post("/experiments", json=bad_name)
    assert answer.status_code == 422
    assert answer.json()["detail"][0]["loc"] == ["body", "name"]
    extra = {**PAIRWISE, "owner": "me"}
    assert api.post("/experiments", json=extra).json()["detail"][0]["loc"] == ["body", "owner"]
    assert api.get("/experiments").json() == []


def test_unknown_experiment_is_404(api: httpx.Client) -> None:
    assert api.get("/experiments/nope").status_code == 404


def test_entity_upsert_and_list(api: httpx.Client) -> None:
    attrs = {"class": "arm", "features": {"dof": 6, "total_mass": 20.7}}
    created = api.put("/entities/morphology/ur5e", json={"attributes": attrs})
    assert created.status_code == 201 and created.json()["version"] == 1
    same = api.put("/entities/morphology/ur5e", json={"attributes": attrs})
    assert same.status_code == 200 and same.json()["version"] == 1
    changed = api.put("/entities/morphology/ur5e", json={"attributes": {**attrs, "class": "x"}})
    assert changed.status_code == 200 and changed.json()["version"] == 2
    listed = api.get("/entities/morphology").json()
    assert [(e["name"], e["attributes"]["class"]) for e in listed] == [("ur5e", "x")]


def test_changing_a_referenced_entity_needs_force(api: httpx.Client) -> None:
    attrs = {"class": "arm"}
    api.put("/entities/morphology/ur5e", json={"attributes": attrs})
    api.post("/experiments", json=PAIRWISE)
    api.post(f"/experiments/{EXP}/results", json={"rows": [row("ur5e", "panda", 0)]})
    refused = api.put("/entities/morphology/ur5e", json={"attributes": {"class": "humanoid"}})
    assert refused.status_code == 409 and EXP in refused.json()["detail"]
    assert api.get("/entities/morphology").json()[0]["attributes"] == attrs
    forced = api.put(
        "/entities/morphology/ur5e", params={"force": "true"}, json={"attributes": {"class": "h"}}
    )
    assert forced.status_code == 200 and forced.json()["version"] == 2


def test_bad_entity_body_is_422(api: httpx.Client) -> None:
    answer = api.put("/entities/morphology/ur5e", json={"attributes": {}, "extra": 1})
    assert answer.status_code == 422
    assert answer.json()["detail"][0]["loc"] == ["body", "extra"]
    assert api.put("/entities/Bad Kind/ur5e", json={"attributes": {}}).status_code == 422
    assert api.get("/entities/morphology").json() == []


def test_healthz(api: httpx.Client) -> None:
    body = api.get("/healthz").json()
    assert body["status"] == "ok" and body["schema_current"] is True
    assert body["database"] in {"sqlite", "postgresql"}


def test_openapi_docs(api: httpx.Client) -> None:
    assert api.get("/docs").status_code == 200
    document = api.get("/openapi.json").json()
    paths = document["paths"]
    assert "/experiments/{name}/results" in paths and "/experiments/{name}/units" in paths
    body = paths["/experiments/{name}/results"]["post"]["requestBody"]
    ref = body["content"]["application/json"]["schema"]["$ref"].rsplit("/", 1)[-1]
    assert "rows" in document["components"]["schemas"][ref]["properties"]
