"""Token management: ``gate token create | list | revoke`` and the admin routes.

A revoked token is refused at the next request, tokens are found by their digest,
and no token reaches a log line of the server.
"""

from __future__ import annotations

import hashlib
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import httpx
import pytest
from sqlalchemy import event

from gate_service.cli import main
from gate_service.db import tokens
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from tests.utils.factories import PAIRWISE
from tests.utils.paths import REPO
from tests.utils.server import gate_env, start_server

TOKEN = re.compile(r"^gate_[A-Za-z0-9_-]{43}$")


def _auth(token: str) -> dict[str, str]:
    return {"authorization": f"Bearer {token}"}


def _gate(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, url: str, *argv: str
) -> tuple[int, str, str]:
    monkeypatch.setenv("GATE_DATABASE_URL", url)
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_cli_create_list_revoke(
    database: Database, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    url = database.url
    status, out, err = _gate(
        capsys, monkeypatch, url, "token", "create", "--role", "producer", "--name", "lab"
    )
    assert status == 0
    secret = out.strip()
    assert TOKEN.match(secret) and "shown only once" in err
    _gate(capsys, monkeypatch, url, "token", "create", "--role", "read", "--name", "dash")

    status, out, _ = _gate(capsys, monkeypatch, url, "token", "list")
    assert status == 0 and secret not in out
    lines = out.splitlines()
    assert lines[0].split() == ["id", "name", "role", "created", "last", "used"]
    first = lines[1].split()
    assert first[:3] == ["1", "lab", "producer"] and first[-1] == "never"
    assert lines[2].split()[:3] == ["2", "dash", "read"]

    with database.session() as session:
        assert tokens.authenticate(session, secret) == "producer"
    _, out, _ = _gate(capsys, monkeypatch, url, "token", "list")
    assert out.splitlines()[1].split()[-1] != "never"  # last used is noted

    status, out, _ = _gate(capsys, monkeypatch, url, "token", "revoke", "1")
    assert status == 0 and "token 1 (producer, lab) revoked" in out
    with database.session() as session:
        assert tokens.authenticate(session, secret) is None
    _, out, _ = _gate(capsys, monkeypatch, url, "token", "list")
    assert [line.split()[0] for line in out.splitlines()[1:]] == ["2"]
    _, out, _ = _gate(capsys, monkeypatch, url, "token", "list", "--all")
    assert out.splitlines()[0].split()[-1] == "revoked"
    assert [line.split()[0] for line in out.splitlines()[1:]] == ["1", "2"]

    for missing in ("99", "3000000000", "-1"):
        status, _, err = _gate(capsys, monkeypatch, url, "token", "revoke", missing)
        assert status == 2 and err.strip() == f"gate: error: no token with id {missing}"


def test_admin_routes_create_list_revoke(api: httpx.Client, database: Database) -> None:
    with database.session() as session:
        admin = tokens.create(session, "admin", "root")
    made = api.post("/tokens", json={"role": "producer", "name": "ci"}, headers=_auth(admin))
    assert made.status_code == 201, made.text
    body = made.json()
    secret = body["token"]
    assert TOKEN.match(secret)
    assert body["info"]["name"] == "ci" and body["info"]["role"] == "producer"
    assert body["info"]["last_used_at"] is None and body["info"]["revoked_at"] is None

    assert api.post("/experiments", json=PAIRWISE, headers=_auth(admin)).status_code == 201
    assert api.get("/experiments", headers=_auth(secret)).status_code == 200

    listed = api.get("/tokens", headers=_auth(admin))
    assert listed.status_code == 200
    assert secret not in listed.text and admin not in listed.text
    assert hashlib.sha256(secret.encode()).hexdigest() not in listed.text
    rows = {t["name"]: t for t in listed.json()["tokens"]}
    assert set(rows) == {"root", "ci"}
    assert set(rows["ci"]) == {"id", "name", "role", "created_at", "last_used_at", "revoked_at"}
    assert rows["ci"]["last_used_at"] is not None

    # only admins manage tokens
    assert api.get("/tokens", headers=_auth(secret)).status_code == 403
    assert api.post("/tokens", json={"role": "admin"}, headers=_auth(secret)).status_code == 403
    assert api.post("/tokens", json={"role": "root"}, headers=_auth(admin)).status_code == 422

    revoked = api.delete(f"/tokens/{rows['ci']['id']}", headers=_auth(admin))
    assert revoked.status_code == 200 and revoked.json()["revoked_at"] is not None
    refused = api.get("/experiments", headers=_auth(secret))
    assert refused.status_code == 401 and "revoked" in refused.json()["detail"]
    assert [t["name"] for t in api.get("/tokens", headers=_auth(admin)).json()["tokens"]] == [
        "root"
    ]
    everything = api.get("/tokens", params={"include_revoked": "true"}, headers=_auth(admin))
    assert len(everything.json()["tokens"]) == 2
    assert api.delete("/tokens/999", headers=_auth(admin)).status_code == 404


def test_a_token_revoked_from_the_command_line_is_refused_at_once(
    database: Database, tmp_path: Path
) -> None:
    with database.session() as session:
        created = tokens.create_token(session, "admin", "ops")
        tokens.create(session, "admin", "other")  # so that the service stays out of open mode
    with start_server(database.url, tmp_path / "server.log") as server:
        with server.client(created.token) as http:
            assert http.get("/experiments").status_code == 200
            done = subprocess.run(
                [sys.executable, "-m", "gate_service.cli", "token", "revoke", str(created.info.id)],
                env=gate_env(database.url),
                cwd=REPO,
                capture_output=True,
                text=True,
                timeout=60,
            )
            assert done.returncode == 0, done.stderr
            # the very next request: nothing cached the token's role
            answer = http.get("/experiments")
            assert answer.status_code == 401


def test_a_token_is_looked_up_by_its_digest_only(database: Database) -> None:
    """The secret never reaches the database: only its SHA-256 digest is sent to it."""
    with database.session() as session:
        secret = tokens.create(session, "read", "probe")
    sent: list[Any] = []

    def note(_conn: Any, _cursor: Any, statement: str, parameters: Any, *_args: Any) -> None:
        sent.append((statement, parameters))

    event.listen(database.engine, "before_cursor_execute", note)
    try:
        with database.session() as session:
            assert tokens.authenticate(session, secret) == "read"
            altered = secret[:-1] + ("y" if secret.endswith("x") else "x")  # never itself
            assert tokens.authenticate(session, altered) is None
    finally:
        event.remove(database.engine, "before_cursor_execute", note)
    assert sent and secret not in repr(sent)
    assert hashlib.sha256(secret.encode()).hexdigest() in repr(sent)


def test_no_token_appears_in_a_log_line(sqlite_url: str, tmp_path: Path) -> None:
    database = Database(sqlite_url)
    upgrade(database.engine)
    with database.session() as session:
        admin = tokens.create(session, "admin", "root")
    database.dispose()
    log = tmp_path / "server.log"
    with start_server(sqlite_url, log, log_level="debug") as server, server.client(admin) as http:
        made = http.post("/tokens", json={"role": "read", "name": "leaky"}).json()["token"]
        http.get("/experiments", headers=_auth(made)).raise_for_status()
        http.get("/experiments", headers=_auth(made + "x"))  # a wrong token, 401
        # where a careless client puts a token, the access log would show it
        assert http.get("/experiments", params={"token": made}).status_code == 422
        http.get(f"/tokens/{made}")
        with httpx.Client(base_url=server.url, timeout=30) as browser:
            browser.post(
                "/login",
                content=f"token={made}&next=/",
                headers={"content-type": "application/x-www-form-urlencoded"},
            )
    text = log.read_text(errors="replace")
    assert "GET /experiments?token=gate_[redacted]" in text  # the lines are there, redacted
    for secret in (admin, made):
        assert secret not in text
        assert secret[5:] not in text


def test_the_log_filter_redacts_messages_arguments_and_tracebacks() -> None:
    import logging

    from gate_service.api.security import RedactTokens

    secret = "gate_" + "A" * 43
    try:
        raise ValueError(f"bad {secret}")
    except ValueError:
        record = logging.LogRecord(
            "gate", logging.ERROR, __file__, 1, "got %s", (secret,), sys.exc_info()
        )
    assert RedactTokens().filter(record)
    line = logging.Formatter().format(record)
    assert secret not in line
    assert line.count("gate_[redacted]") == 2
