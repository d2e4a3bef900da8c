"""Fixtures of the dashboard tests: an in-process app holding the synthetic producer's
small planted data and one claim of each interval kind (SQLite; the API tests of
history and filters also run on PostgreSQL through the shared ``client`` fixture)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from gate_service.api.app import create_app
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.settings import Settings
from tests.web.data import load_synthetic, post_claims


@pytest.fixture(scope="module")
def loaded(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Database, dict[str, Any]]]:
    """A migrated SQLite file with the small planted data and the claims of `data.CLAIMS`
    evaluated; yields the database and the verdicts by claim name."""
    path: Path = tmp_path_factory.mktemp("web") / "gate.db"
    database = Database(f"sqlite:///{path}")
    upgrade(database.engine)
    app = create_app(Settings(database_url=database.url), database)
    with TestClient(app) as client:
        load_synthetic(client)
        verdicts = post_claims(client)
    yield database, verdicts
    database.dispose()


@pytest.fixture
def pages(loaded: tuple[Database, dict[str, Any]]) -> Iterator[TestClient]:
    """An in-process client on the loaded database that asks for HTML, as a browser does."""
    database, _ = loaded
    app = create_app(Settings(database_url=database.url), database)
    with TestClient(app, headers={"accept": "text/html,*/*;q=0.8"}) as client:
        yield client
