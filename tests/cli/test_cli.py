"""The ``gate`` command line, run as a real process."""

from __future__ import annotations

import json
import os
import re
import socket
import subprocess
import sys
from pathlib import Path

import httpx
import pytest

from gate_service.db.engine import Database
from gate_service.db.migrate import head_revision, upgrade
from tests.utils.paths import REPO
from tests.utils.server import gate_env, start_server


def gate(
    *args: str, env: dict[str, str] | None = None, cwd: Path = REPO, timeout: int = 120
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gate_service.cli", *args],
        env=env or dict(os.environ),
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_help_and_version() -> None:
    assert "serve" in gate("--help").stdout
    assert gate("--version").stdout.strip() == "gate 0.1.0"


def test_schemas_export(tmp_path: Path) -> None:
    done = gate("schemas", "export", str(tmp_path / "out"))
    assert done.returncode == 0, done.stderr
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert "ResultRow.schema.json" in names and "ClaimSpec.schema.json" in names
    json.loads((tmp_path / "out" / "ExperimentSpec.schema.json").read_text())


def test_db_upgrade_then_token_create(db_url: str) -> None:
    env = gate_env(db_url)
    if db_url.startswith("sqlite"):  # a new SQLite file is migrated: make an older one
        older = Database(db_url)
        upgrade(older.engine, "0002")
        older.dispose()
    refused = gate("token", "create", "--role", "admin", env=env)
    assert refused.returncode == 2
    assert refused.stderr.count("\n") == 1 and "gate db upgrade" in refused.stderr
    upgraded = gate("db", "upgrade", env=env)
    assert upgraded.returncode == 0 and f"revision {head_revision()}" in upgraded.stdout
    created = gate("token", "create", "--role", "producer", env=env)
    assert created.returncode == 0
    token = created.stdout.strip()
    assert token.startswith("gate_") and "only once" in created.stderr
    bad = gate("token", "create", "--role", "root", env=env)
    assert bad.returncode == 2 and "invalid choice" in bad.stderr


def test_serve_refuses_an_unmigrated_database(tmp_path: Path) -> None:
    older = Database(f"sqlite:///{tmp_path / 'other.db'}")
    upgrade(older.engine, "0002")  # an older schema (a new or empty file is migrated)
    older.dispose()
    env = gate_env(f"sqlite:///{tmp_path / 'other.db'}")
    done = gate("serve", "--port", "1", env=env)
    assert done.returncode == 2
    assert done.stderr.strip().startswith("gate: error:") and "gate db upgrade" in done.stderr
    assert done.stderr.count("\n") == 1


def test_serve_migrates_the_embedded_default_and_runs_open_on_loopback(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k != "GATE_DATABASE_URL"}
    refused = gate("serve", "--host", "0.0.0.0", "--port", "1", env=env, cwd=tmp_path)
    assert refused.returncode == 2 and "refusing to bind 0.0.0.0" in refused.stderr
    assert not (tmp_path / "gate.db").exists()  # a refused start leaves no file behind
    server = start_server(f"sqlite:///{tmp_path / 'gate.db'}", tmp_path / "log")
    try:
        assert httpx.get(f"{server.url}/healthz").json()["schema_current"] is True
    finally:
        server.stop()
    assert "open mode" in (tmp_path / "log").read_text()


def test_a_token_lets_the_service_leave_loopback(sqlite_url: str, tmp_path: Path) -> None:
    env = gate_env(sqlite_url)
    gate("db", "upgrade", env=env)
    admin = gate("token", "create", "--role", "admin", env=env).stdout.strip()
    server = start_server(sqlite_url, tmp_path / "log")
    try:
        assert "open mode" not in (tmp_path / "log").read_text()
        with server.client() as anonymous:
            assert anonymous.post("/experiments", json={}).status_code == 401
        with server.client(admin) as authorised:
            assert authorised.get("/experiments").status_code == 200
    finally:
        server.stop()


@pytest.mark.slow
@pytest.mark.usefixtures("menagerie_root")  # the demo child loads robot models
def test_demo_runs_the_smoke_plan_and_prints_verdicts() -> None:
    done = gate("demo", "--smoke", timeout=900)  # in the checkout ./data would be loaded
    assert done.returncode == 0, done.stderr
    assert "embodiment plan smoke: 20 items run" in done.stdout
    assert "embodiment.pairwise.v1: 12 units from 12 rows" in done.stdout
    for name in ("distance-beats-target-prior", "oracle-beats-class-bit", "pairwise-law-distance",
                 "sources-differ-beyond-noise", "transfer-gain-variance"):
        assert name in done.stdout
    assert re.search(r"^gate demo: \d+ claims in \d+ s: ", done.stdout, re.M), done.stdout


def test_serve_on_a_port_in_use_is_one_line(sqlite_url: str) -> None:
    env = gate_env(sqlite_url)
    assert gate("db", "upgrade", env=env).returncode == 0
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        done = gate("serve", "--port", str(port), env=env)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    errors = [line for line in done.stderr.splitlines() if line.startswith("gate: error:")]
    assert errors == [f"gate: error: cannot listen on 127.0.0.1:{port}: Address already in use"]
    assert "gate: listening on" not in done.stderr


def test_serve_reports_the_port_it_bound_once_before_serving(
    sqlite_url: str, tmp_path: Path
) -> None:
    gate("db", "upgrade", env=gate_env(sqlite_url))
    with start_server(sqlite_url, tmp_path / "log") as server:
        assert httpx.get(f"{server.url}/healthz").status_code == 200
    log = (tmp_path / "log").read_text()
    listening = [line for line in log.splitlines() if line.startswith("gate: listening on")]
    assert listening == [f"gate: listening on {server.url}"]
    assert re.fullmatch(r"http://127\.0\.0\.1:\d+", server.url) and not server.url.endswith(":0")
