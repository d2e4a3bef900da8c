"""Issue 24, D14: revoking the last token never reopens the store by itself.

On loopback, revoking the only token used to return the service to open mode, so the
revoked token was admitted again (200). Now open mode needs an admin's explicit
``gate token open-mode --confirm`` (refused while any token is active), and a revoked
token is 401 whenever it is presented, in open mode too. SQLite and PostgreSQL.
"""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from gate_service.cli import main
from gate_service.db import tokens
from gate_service.db.engine import Database


def _auth(token: str) -> dict[str, str]:
    return {"authorization": f"Bearer {token}"}


def _gate(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, url: str, *argv: str
) -> tuple[int, str, str]:
    monkeypatch.setenv("GATE_DATABASE_URL", url)
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_revoking_the_last_token_keeps_the_store_closed(
    client: TestClient,
    database: Database,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    assert client.get("/experiments").status_code == 200  # open: no token ever existed
    with database.session() as session:
        created = tokens.create_token(session, "admin", "only")
    assert client.get("/experiments", headers=_auth(created.token)).status_code == 200
    assert (
        client.delete(f"/tokens/{created.info.id}", headers=_auth(created.token)).status_code == 200
    )
    # the only token is revoked: still 401 with it, and 401 without one
    assert client.get("/experiments", headers=_auth(created.token)).status_code == 401
    assert client.get("/experiments").status_code == 401

    # open mode needs --confirm, and no active token
    status, _, err = _gate(capsys, monkeypatch, database.url, "token", "open-mode")
    assert status == 2 and "--confirm" in err
    with database.session() as session:
        other = tokens.create_token(session, "read", "other")
    status, _, err = _gate(capsys, monkeypatch, database.url, "token", "open-mode", "--confirm")
    assert status == 2 and "revoke them first" in err
    assert client.get("/experiments").status_code == 401
    with database.session() as session:
        tokens.revoke(session, other.info.id)
    status, out, _ = _gate(capsys, monkeypatch, database.url, "token", "open-mode", "--confirm")
    assert status == 0 and "2 revoked token(s) released" in out

    # open again, by the admin's choice; the revoked tokens stay refused
    assert client.get("/experiments").status_code == 200
    for secret in (created.token, other.token):
        assert client.get("/experiments", headers=_auth(secret)).status_code == 401

    # a new token closes it again, and revoking that one does not reopen it
    with database.session() as session:
        third = tokens.create_token(session, "admin", "third")
    assert client.get("/experiments").status_code == 401
    with database.session() as session:
        tokens.revoke(session, third.info.id)
    assert client.get("/experiments").status_code == 401
    assert client.get("/experiments", headers=_auth(third.token)).status_code == 401
