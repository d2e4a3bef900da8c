"""``gate serve`` on any SQLite file: a new or empty one is migrated, an older one needs
``gate db upgrade``, and a refused start leaves no file behind."""

from __future__ import annotations

import socket
import subprocess
import sys
from pathlib import Path

from gate_service.db.engine import Database
from gate_service.db.migrate import current_revision, head_revision, upgrade
from tests.utils.factories import PAIRWISE
from tests.utils.paths import REPO
from tests.utils.server import gate_env, start_server


def _serve(url: str, *args: str) -> subprocess.CompletedProcess[str]:
    """``gate serve`` expected to refuse: it exits by itself."""
    return subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "serve", "--port", "0", *args],
        env=gate_env(url),
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )


def _revision(url: str) -> str | None:
    database = Database(url)
    try:
        return current_revision(database.engine)
    finally:
        database.dispose()


def _files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name != "server.log")


def test_a_new_sqlite_file_is_migrated_on_start(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'new.db'}"
    with start_server(url, tmp_path / "server.log") as server, server.client() as http:
        assert http.post("/experiments", json=PAIRWISE).status_code == 201
    assert _revision(url) == head_revision()


def test_an_empty_sqlite_file_is_migrated_on_start(tmp_path: Path) -> None:
    path = tmp_path / "empty.db"
    path.touch()
    url = f"sqlite:///{path}"
    with start_server(url, tmp_path / "server.log") as server, server.client() as http:
        assert http.post("/experiments", json=PAIRWISE).status_code == 201
    assert _revision(url) == head_revision()


def test_an_older_database_still_needs_gate_db_upgrade(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'old.db'}"
    database = Database(url)
    upgrade(database.engine, "0002")
    database.dispose()
    refused = _serve(url)
    assert refused.returncode == 2, refused.stderr
    line = refused.stderr.strip().splitlines()[-1]
    assert "schema revision 0002" in line and "run `gate db upgrade` first" in line
    assert _revision(url) == "0002"  # untouched


def test_a_refused_start_leaves_no_file_behind(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'never.db'}"
    # open mode on a public address
    refused = _serve(url, "--host", "0.0.0.0")
    assert refused.returncode == 2 and "refusing to bind 0.0.0.0" in refused.stderr
    assert _files(tmp_path) == []
    # several workers on SQLite
    refused = _serve(url, "--workers", "2")
    assert refused.returncode == 2
    assert "--workers 2 needs PostgreSQL" in refused.stderr and "SQLite" in refused.stderr
    assert _files(tmp_path) == []
    # a port that is taken
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = str(taken.getsockname()[1])
        refused = subprocess.run(
            [sys.executable, "-m", "gate_service.cli", "serve", "--port", port],
            env=gate_env(url),
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=120,
        )
    assert refused.returncode == 2 and f"cannot listen on 127.0.0.1:{port}" in refused.stderr
    assert _files(tmp_path) == []
