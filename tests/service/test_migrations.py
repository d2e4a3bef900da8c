"""Migrations: an upgraded empty database equals the ORM metadata."""

from __future__ import annotations

from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext

from gate_service.db.engine import Database
from gate_service.db.migrate import current_revision, downgrade, head_revision, upgrade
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


def _refs(database: Database) -> list[tuple[int, str, str]]:
    with database.engine.connect() as conn:
        found = conn.exec_driver_sql(
            "SELECT experiment_id, kind, name FROM entity_refs ORDER BY experiment_id, kind, name"
        )
        return [tuple(r) for r in found]  # type: ignore[misc]


def _table_sql(database: Database, name: str) -> str:
    with database.engine.connect() as conn:
        sql = conn.exec_driver_sql(
            "SELECT sql FROM sqlite_master WHERE type = 'table' AND name = ?", (name,)
        ).scalar_one()
    return str(sql)


def test_0006_rebuilds_entity_refs_without_rowid_keeping_every_reference(
    sqlite_url: str,
) -> None:
    """Refs stored under 0005 (a rowid table) are all there after 0006 (WITHOUT ROWID), the
    foreign key still cascades, and the downgrade gives the rowid table back, rows kept."""
    database = Database(sqlite_url)
    upgrade(database.engine, "0005")
    with database.engine.begin() as conn:
        conn.exec_driver_sql(
            "INSERT INTO experiments (id, name, spec, spec_hash, created_at) VALUES "
            "(1, 'a', '{}', 'h', '2026-01-01'), (2, 'b', '{}', 'h', '2026-01-01')"
        )
        conn.exec_driver_sql(
            "INSERT INTO entity_refs (experiment_id, kind, name) VALUES "
            "(1, 'morphology', 'ur5e'), (1, 'morphology', 'go2'), (2, 'arm', 'panda')"
        )
    before = _refs(database)
    assert "WITHOUT ROWID" not in _table_sql(database, "entity_refs")
    upgrade(database.engine)
    assert "WITHOUT ROWID" in _table_sql(database, "entity_refs")
    assert _refs(database) == before
    with database.engine.begin() as conn:
        conn.exec_driver_sql("DELETE FROM experiments WHERE id = 2")  # foreign_keys=ON
    assert _refs(database) == [r for r in before if r[0] == 1]
    downgrade(database.engine, "0005")
    assert "WITHOUT ROWID" not in _table_sql(database, "entity_refs")
    assert _refs(database) == [r for r in before if r[0] == 1]
    database.dispose()
