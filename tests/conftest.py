"""Fixtures: databases (a real SQLite file, a real PostgreSQL server), in-process apps,
and real uvicorn servers on ephemeral loopback ports."""

from __future__ import annotations

import os
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest
from fastapi.testclient import TestClient
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url

from gate_service.api.app import create_app
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.server import free_port
from gate_service.settings import Settings

REPO = Path(__file__).resolve().parents[1]
# Real robot models: .ci/run sets MENAGERIE_ROOT; locally it defaults to ../shared/menagerie.
if not os.environ.get("MENAGERIE_ROOT") and (REPO.parent / "shared" / "menagerie").is_dir():
    os.environ["MENAGERIE_ROOT"] = str(REPO.parent / "shared" / "menagerie")
POSTGRES_URL = os.environ.get("GATE_TEST_POSTGRES_URL")
REQUIRE_POSTGRES = os.environ.get("GATE_REQUIRE_POSTGRES") == "1"


def _postgres_or_skip() -> str:
    if POSTGRES_URL:
        return POSTGRES_URL
    if REQUIRE_POSTGRES:
        pytest.fail("GATE_REQUIRE_POSTGRES=1 but GATE_TEST_POSTGRES_URL is not set")
    pytest.skip("no PostgreSQL server: set GATE_TEST_POSTGRES_URL (.ci/run does)")


@pytest.fixture
def postgres_url() -> Iterator[str]:
    """A fresh, empty database on the test PostgreSQL server, dropped afterwards."""
    admin_url = _postgres_or_skip()
    name = f"gate_test_{uuid.uuid4().hex[:12]}"
    admin = create_engine(admin_url, isolation_level="AUTOCOMMIT")
    with admin.connect() as conn:
        conn.execute(text(f'CREATE DATABASE "{name}"'))
    url = make_url(admin_url).set(database=name).render_as_string(hide_password=False)
    yield url
    with admin.connect() as conn:
        conn.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
    admin.dispose()


@pytest.fixture
def sqlite_url(tmp_path: Path) -> str:
    return f"sqlite:///{tmp_path / 'gate.db'}"


@pytest.fixture(params=["sqlite", "postgres"])
def db_url(request: pytest.FixtureRequest) -> str:
    """Every test that takes this runs on a SQLite file and on PostgreSQL."""
    name = "sqlite_url" if request.param == "sqlite" else "postgres_url"
    url: str = request.getfixturevalue(name)
    return url


@pytest.fixture
def database(db_url: str) -> Iterator[Database]:
    db = Database(db_url)
    upgrade(db.engine)
    yield db
    db.dispose()


@pytest.fixture
def client(database: Database) -> Iterator[TestClient]:
    """An in-process client (no sockets) on a migrated database."""
    app = create_app(Settings(database_url=database.url), database)
    with TestClient(app) as test_client:
        yield test_client


@dataclass
class LiveServer:
    url: str
    process: subprocess.Popen[bytes]
    database_url: str
    log: Path

    def client(self, token: str | None = None) -> httpx.Client:
        headers = {"authorization": f"Bearer {token}"} if token else {}
        return httpx.Client(base_url=self.url, headers=headers, timeout=60)

    def kill(self) -> None:
        self.process.kill()
        self.process.wait(timeout=30)

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.kill()


def gate_env(database_url: str, **extra: str) -> dict[str, str]:
    env = dict(os.environ)
    env["GATE_DATABASE_URL"] = database_url
    env.update(extra)
    return env


def start_server(database_url: str, log: Path, **env: str) -> LiveServer:
    """``gate serve`` as a real process on a free loopback port; waits for /healthz."""
    port = free_port()
    handle = log.open("ab")
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "gate_service.cli",
            "serve",
            "--port",
            str(port),
            "--log-level",
            "warning",
        ],
        env=gate_env(database_url, **env),
        stdout=handle,
        stderr=subprocess.STDOUT,
        cwd=REPO,
    )
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"gate serve exited {process.returncode}: {log.read_text()}")
        try:
            if httpx.get(f"{url}/healthz", timeout=1).status_code == 200:
                return LiveServer(url, process, database_url, log)
        except httpx.TransportError:
            pass
        time.sleep(0.05)
    process.kill()
    raise RuntimeError(f"gate serve did not answer on {url}: {log.read_text()}")


@pytest.fixture
def live_server(database: Database, tmp_path: Path) -> Iterator[LiveServer]:
    """A real uvicorn server (``gate serve``) on the migrated test database."""
    server = start_server(database.url, tmp_path / "server.log")
    yield server
    server.stop()


@pytest.fixture(params=["in_process", "uvicorn"])
def api(
    request: pytest.FixtureRequest, database: Database, tmp_path: Path
) -> Iterator[httpx.Client]:
    """The API over both transports: in-process (TestClient) and a real uvicorn server."""
    if request.param == "in_process":
        yield request.getfixturevalue("client")
        return
    server = start_server(database.url, tmp_path / "server.log")
    with server.client() as http:
        yield http
    server.stop()
