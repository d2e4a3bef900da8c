"""Issue 24's input defects, on SQLite and PostgreSQL (in-process app, real databases).

- D2/D3: NUL (U+0000) in any text that reaches storage or a CSV is a 422 naming the
  field, the same on both databases, and nothing is stored;
- I2: a JSON object that repeats a key is a 422 (``{"role": "read", "role": "admin"}``
  made an admin token), on the batch route's fast path as on every other route;
- I3: a JSON body in another charset than UTF-8 is a 415;
- I4: claim integer fields take integers only (``"n_boot": 1e6`` is a 422).
"""

from __future__ import annotations

import copy
import json
from typing import Any

import pytest
from fastapi.testclient import TestClient

from gate_service.db import tokens
from gate_service.db.engine import Database
from gate_service.errors import Invalid
from schemas import ProducerInfo, ResultRow

JSON = {"content-type": "application/json"}

TEXTUAL: dict[str, Any] = {
    "name": "nul.v1",
    "unit_keys": ["source", "target"],
    "replicate_key": "seed",
    "measures": {"score": {"type": "real"}},
    "covariates": {"family": "category"},
}


def _row(**changes: Any) -> dict[str, Any]:
    row: dict[str, Any] = {
        "unit": {"source": "a", "target": "b"},
        "replicate": "s1",
        "measures": {"score": 0.5},
        "covariates": {"family": "arm"},
        "producer": {"name": "p", "version": "1.0", "run_id": "r1"},
    }
    for path, value in changes.items():
        *parents, last = path.split(".")
        node = row
        for part in parents:
            node = node[part]
        node[last] = value
    return row


NUL_FIELDS = {
    "unit.source": ["body", "rows", 0, "unit", "source"],
    "replicate": ["body", "rows", 0, "replicate"],
    "covariates.family": ["body", "rows", 0, "covariates", "family"],
    "producer.version": ["body", "rows", 0, "producer", "version"],
    "producer.run_id": ["body", "rows", 0, "producer", "run_id"],
}


def _locs(response: Any) -> list[list[Any]]:
    return [e["loc"] for e in response.json()["detail"]]


@pytest.mark.parametrize("field", sorted(NUL_FIELDS))
@pytest.mark.parametrize("dry_run", [False, True])
def test_nul_in_a_row_is_a_422_naming_the_field(
    client: TestClient, field: str, dry_run: bool
) -> None:
    assert client.post("/experiments", json=TEXTUAL).status_code in (200, 201)
    params = {"dry_run": "true"} if dry_run else None
    bad = {"rows": [_row(), _row(**{field: "x\u0000y"})]}
    bad["rows"][1]["replicate"] = bad["rows"][1]["replicate"] if field == "replicate" else "s2"
    answer = client.post("/experiments/nul.v1/results", json=bad, params=params)
    assert answer.status_code == 422, answer.text
    loc = NUL_FIELDS[field]
    loc[2] = 1
    assert _locs(answer) == [loc]
    assert "NUL" in answer.json()["detail"][0]["msg"]
    assert client.get("/experiments/nul.v1/results").json()["rows"] == []
    # the same batch without the NUL is stored, and exported as CSV without a NUL byte
    good = {"rows": [_row(), _row(replicate="s2")]}
    assert client.post("/experiments/nul.v1/results", json=good).json()["inserted"] == 2
    assert b"\x00" not in client.get("/experiments/nul.v1/results?format=csv").content


def test_nul_in_other_bodies_is_a_422_naming_the_field(client: TestClient) -> None:
    spec = {**TEXTUAL, "description": "has \u0000 a nul"}
    answer = client.post("/experiments", json=spec)
    assert answer.status_code == 422 and _locs(answer) == [["body", "description"]]
    answer = client.post("/tokens", json={"role": "read", "name": "lab\u0000"})
    assert answer.status_code == 422 and _locs(answer) == [["body", "name"]]
    answer = client.put("/entities/thing/a", json={"attributes": {"class": "a\u0000"}})
    assert answer.status_code == 422 and _locs(answer) == [["body", "attributes", "class"]]
    answer = client.put("/entities/thing/a", json={"attributes": {"cl\u0000ass": "a"}})
    assert answer.status_code == 422 and _locs(answer) == [["body", "attributes", "cl\\u0000ass"]]
    assert client.get("/tokens").json()["tokens"] == []


def test_nul_is_refused_by_the_models_and_the_token_store(database: Database) -> None:
    with pytest.raises(ValueError, match="NUL"):
        ProducerInfo(name="p", version="1\u0000", run_id="r")
    with pytest.raises(ValueError, match="NUL"):
        ResultRow.model_validate({"unit": {"k": "a\u0000"}, "measures": {"m": 1}})
    with database.session() as session, pytest.raises(Invalid, match="NUL"):
        tokens.create(session, "read", "a\u0000b")  # `gate token create --name`


def test_a_repeated_key_is_a_422(client: TestClient) -> None:
    answer = client.post("/tokens", content=b'{"role":"read","role":"admin"}', headers=JSON)
    assert answer.status_code == 422 and _locs(answer) == [["body", "role"]]
    assert client.get("/tokens").json()["tokens"] == []
    assert client.post("/experiments", json=TEXTUAL).status_code in (200, 201)
    good = json.dumps({"rows": [_row()]}, separators=(",", ":"))
    repeats = {
        "unit": good.replace('"source":"a"', '"source":"z","source":"a"'),
        "measures": good.replace('"score":0.5', '"score":9.0,"score":0.5'),
        "covariates": good.replace('"family":"arm"', '"family":"leg","family":"arm"'),
        "producer": good.replace('"run_id":"r1"', '"run_id":"r0","run_id":"r1"'),
        "row": good.replace('"replicate":"s1"', '"replicate":"s0","replicate":"s1"'),
        "spaced": good.replace('"source":"a"', '"source" : "z", "source":"a"'),
        "escaped": good.replace('"source":"a"', '"source":"\\u007a","source":"a"'),
    }
    for what, body in repeats.items():
        for params in (None, {"dry_run": "true"}):
            answer = client.post(
                "/experiments/nul.v1/results", content=body, headers=JSON, params=params
            )
            assert answer.status_code == 422, (what, answer.text)
            assert answer.json()["detail"][0]["type"] == "json_duplicate_key", what
    assert client.get("/experiments/nul.v1/results").json()["rows"] == []
    assert client.post("/experiments/nul.v1/results", content=good, headers=JSON).status_code == 200


@pytest.mark.parametrize("charset", ["utf-16", "latin-1", "UTF-32"])
def test_a_json_body_in_another_charset_is_a_415(client: TestClient, charset: str) -> None:
    answer = client.post(
        "/experiments",
        content=json.dumps(TEXTUAL).encode(charset.lower()),
        headers={"content-type": f"application/json; charset={charset}"},
    )
    assert answer.status_code == 415, answer.text
    assert "charset" in answer.json()["detail"]
    assert client.get("/experiments").json() == []
    for ok in ("utf-8", "UTF-8", '"utf-8"'):
        answer = client.post(
            "/experiments",
            content=json.dumps(TEXTUAL).encode(),
            headers={"content-type": f"application/json; charset={ok}"},
        )
        assert answer.status_code in (200, 201), (ok, answer.text)


CLAIM: dict[str, Any] = {
    "name": "ints",
    "kind": "association",
    "experiment": "nul.v1",
    "outcome": "score",
    "x": {"measure": "score"},
    "n_boot": 200,
    "seed": 1,
}


@pytest.mark.parametrize("field", ["n_boot", "seed"])
@pytest.mark.parametrize("value", [1e3, 200.0, "200", True])
def test_claim_integers_are_strict(client: TestClient, field: str, value: Any) -> None:
    assert client.post("/experiments", json=TEXTUAL).status_code in (200, 201)
    claim = copy.deepcopy(CLAIM)
    claim[field] = value
    answer = client.post("/claims", json=claim)
    assert answer.status_code == 422, answer.text
    assert any(e["loc"][-1] == field for e in answer.json()["detail"]), answer.text
    assert client.get("/claims").json() == []


def test_nul_in_a_path_or_query_parameter_is_a_422(client: TestClient) -> None:
    assert client.post("/experiments", json=TEXTUAL).status_code in (200, 201)
    for path in ("/experiments/nul%00.v1", "/experiments/nul%00.v1/results", "/claims/a%00"):
        answer = client.get(path)
        assert answer.status_code == 422, (path, answer.text)
        assert answer.json()["detail"][0]["type"] == "string_nul"
    answer = client.get("/verdicts", params={"experiment": "a\u0000b"})
    assert answer.status_code == 422, answer.text
    assert answer.json()["detail"][0]["loc"] == ["query", "experiment"]
