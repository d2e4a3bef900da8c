"""Fixtures only: databases (a real SQLite file, a real PostgreSQL server), in-process
apps, real ``gate serve`` processes, and the robot models. Helpers live in tests/utils."""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from fastapi.testclient import TestClient
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url

from gate_service.api.app import create_app
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.settings import Settings
from tests.utils.paths import menagerie_root as find_menagerie_root
from tests.utils.server import LiveServer, start_server


@pytest.fixture(scope="session")
def menagerie_root() -> Iterator[Path | None]:
    """The robot models' folder, exported as ``MENAGERIE_ROOT`` for this session.

    ``.ci/run`` sets the variable; locally it defaults to ``../shared/menagerie``. The
    in-process loaders (``mujoco_menagerie``) read the variable when they load a model,
    so it is set here, for the tests that ask for this fixture, and restored afterwards.
    None where no copy exists (the model tests then try a download, or skip).
    """
    root = find_menagerie_root()
    with pytest.MonkeyPatch.context() as patch:
        if root is not None:
            patch.setenv("MENAGERIE_ROOT", str(root))
        yield root


def _postgres_or_skip() -> str:
    url = os.environ.get("GATE_TEST_POSTGRES_URL")
    if url:
        return url
    if os.environ.get("GATE_REQUIRE_POSTGRES") == "1":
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


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """A PostgreSQL copy of a test behind a real server process is ``slow``.

    Each costs a ``gate serve`` start (2-4 s on 2 cores) on top of a fresh database; the
    SQLite copy of the same test and the in-process PostgreSQL tests stay in the everyday
    loop (``-m "not slow"``), and CI runs everything.
    """
    for item in items:
        callspec = getattr(item, "callspec", None)
        if (
            callspec is not None
            and callspec.params.get("db_url") == "postgres"
            and "live_server" in getattr(item, "fixturenames", ())
        ):
            item.add_marker(pytest.mark.slow)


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


@pytest.fixture
def live_server(database: Database, tmp_path: Path) -> Iterator[LiveServer]:
    """A real uvicorn server (``gate serve``) on the migrated test database."""
    with start_server(database.url, tmp_path / "server.log") as server:
        yield server


@pytest.fixture(params=["in_process", pytest.param("uvicorn", marks=pytest.mark.slow)])
def api(
    request: pytest.FixtureRequest, database: Database, tmp_path: Path
) -> Iterator[httpx.Client]:
    """The API over both transports: in-process (TestClient) and a real uvicorn server.

    The uvicorn half starts a ``gate serve`` process per test (2-4 s each on 2 cores), so
    it is marked slow: the everyday loop runs the routes in-process, CI runs both."""
    if request.param == "in_process":
        yield request.getfixturevalue("client")
        return
    with start_server(database.url, tmp_path / "server.log") as server, server.client() as http:
        yield http
