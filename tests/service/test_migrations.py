"""Migrations: an upgraded empty database equals the ORM metadata."""

from __future__ import annotations

from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext

from gate_service.db.engine import Database
from gate_service.db.migrate import current_revision, head_revision, upgrade
from gate_service.db.models import Base


def test_upgrade_of_an_empty_database_matches_the_models(db_url: str) -> None:
    database = Database(db_url)
    assert current_revision(database.engine) is None
    upgrade(database.engine)
    assert current_revision(database.engine) == head_revision()
    with database.engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn), Base.metadata)
    assert diff == []
    upgrade(database.engine)  # idempotent
    database.dispose()
