"""Bearer tokens with roles read < producer < admin, stored hashed."""

from __future__ import annotations

import hashlib

import httpx
import pytest
from sqlalchemy import select

from gate_service.db import tokens
from gate_service.db.engine import Database
from gate_service.db.models import ApiTokenRow
from tests.utils.factories import PAIRWISE, row

EXP = PAIRWISE["name"]


def _token(database: Database, role: str) -> str:
    with database.session() as session:
        return tokens.create(session, role, f"test-{role}")


def _auth(token: str) -> dict[str, str]:
    return {"authorization": f"Bearer {token}"}


def test_open_mode_without_tokens(api: httpx.Client) -> None:
    assert api.post("/experiments", json=PAIRWISE).status_code == 201


def test_roles_once_a_token_exists(api: httpx.Client, database: Database) -> None:
    admin, producer, read = (_token(database, r) for r in ("admin", "producer", "read"))
    results = f"/experiments/{EXP}/results"
    assert api.post("/experiments", json=PAIRWISE).status_code == 401
    assert api.post("/experiments", json=PAIRWISE, headers=_auth("gate_wrong")).status_code == 401
    assert api.post("/experiments", json=PAIRWISE, headers=_auth(producer)).status_code == 403
    assert api.post("/experiments", json=PAIRWISE, headers=_auth(admin)).status_code == 201

    batch = {"rows": [row()]}
    assert api.post(results, json=batch).status_code == 401
    denied = api.post(results, json=batch, headers=_auth(read))
    assert denied.status_code == 403 and "producer" in denied.json()["detail"]
    assert api.get(results, headers=_auth(read)).json()["rows"] == []
    assert api.post(results, json=batch, headers=_auth(producer)).json()["inserted"] == 1
    assert api.post(results, json=batch, headers=_auth(admin)).json()["duplicates"] == 1

    assert (
        api.put("/entities/morphology/a", json={"attributes": {}}, headers=_auth(read)).status_code
        == 403
    )
    assert (
        api.put(
            "/entities/morphology/a", json={"attributes": {}}, headers=_auth(producer)
        ).status_code
        == 201
    )
    assert api.get(f"/experiments/{EXP}/units").status_code == 401
    assert api.get(f"/experiments/{EXP}/units", headers=_auth(read)).status_code == 200
    assert api.get("/healthz").status_code == 200


def test_tokens_are_stored_hashed(database: Database) -> None:
    token = _token(database, "admin")
    with database.session() as session:
        stored = session.scalars(select(ApiTokenRow.token_hash)).all()
    assert stored == [hashlib.sha256(token.encode()).hexdigest()]
    assert token not in stored


def test_unknown_role_is_refused(database: Database) -> None:
    with database.session() as session, pytest.raises(Exception, match="role: must be one of"):
        tokens.create(session, "root")
