"""The SQLite insert of a batch: multi-row VALUES statements in power-of-two chunks.

What lands must be exactly the prepared rows, in batch order, with one entity reference
per distinct name, whatever the chunking, including on a SQLite whose parameter limit
is the 999 of releases before 3.32.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy import event

from gate_service.db import experiments, results
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.db.results import _CHUNK_ROWS, _chunk_sizes, _rows_per_statement
from gate_service.ingest import prepare_batch
from schemas import ExperimentSpec
from tests.utils.factories import PAIRWISE, row


def test_chunk_sizes_are_full_chunks_then_the_binary_digits_of_the_rest() -> None:
    assert _chunk_sizes(0) == []
    assert _chunk_sizes(1) == [1]
    assert _chunk_sizes(1000) == [512, 256, 128, 64, 32, 8]
    assert _chunk_sizes(1029) == [512, 512, 4, 1]
    assert _chunk_sizes(10_000) == [512] * 19 + [256, 16]
    assert _chunk_sizes(1000, top=128) == [128] * 7 + [64, 32, 8]
    for n in range(0, 3000, 7):
        sizes = _chunk_sizes(n)
        assert sum(sizes) == n
        assert all(s & (s - 1) == 0 and s <= _CHUNK_ROWS for s in sizes)
    # every size a batch can need is one of 10 statement texts
    assert {s for n in range(20_000) for s in _chunk_sizes(n)} == {2**k for k in range(10)}


def _database(path: Path, variable_limit: int | None) -> Database:
    database = Database(f"sqlite:///{path}")
    if variable_limit is not None:

        @event.listens_for(database.engine, "connect")
        def _limit(dbapi_connection: Any, _record: Any) -> None:
            dbapi_connection.setlimit(sqlite3.SQLITE_LIMIT_VARIABLE_NUMBER, variable_limit)

    upgrade(database.engine)
    return database


@pytest.fixture(params=[None, 999], ids=["default-limit", "limit-999"])
def database(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[Database]:
    db = _database(tmp_path / "gate.db", request.param)
    yield db
    db.dispose()


def _rows(n: int) -> list[dict[str, Any]]:
    # 1,300 rows over 650 units (two seeds each) and 650 + 13 entity names
    return [
        row(f"s{i // 2}", f"t{i % 13}", i % 2, transfer=(i % 50) / 50, distance=i / 7)
        for i in range(n)
    ]


def test_a_batch_is_stored_exactly_as_prepared_in_batch_order(database: Database) -> None:
    spec = ExperimentSpec.model_validate(PAIRWISE)
    body = json.dumps({"rows": _rows(1300)}).encode()
    prepared = prepare_batch(spec, body).rows
    with database.session() as session:
        experiments.register(session, spec)
        answer = results.ingest(session, spec.name, body)
    assert (answer.inserted, answer.duplicates) == (1300, 0)
    with database.engine.connect() as conn:
        stored = conn.exec_driver_sql(
            "SELECT unit_key, replicate, measures, covariates FROM results ORDER BY id"
        ).all()
        refs = conn.exec_driver_sql("SELECT kind, name FROM entity_refs").all()
        batches = conn.exec_driver_sql("SELECT n_rows, inserted FROM ingest_batches").all()
    assert [tuple(r) for r in stored] == [
        (r.unit_key, r.replicate, r.measures, r.covariates) for r in prepared
    ]
    names = {f"s{i}" for i in range(650)} | {f"t{j}" for j in range(13)}
    assert sorted(tuple(r) for r in refs) == sorted(("morphology", n) for n in names)
    assert [tuple(b) for b in batches] == [(1300, 1300)]
    with database.session() as session:  # the retry is all duplicates, nothing written
        again = results.ingest(session, spec.name, body)
    assert (again.inserted, again.duplicates) == (0, 1300)


def test_statements_shrink_to_fit_the_parameter_limit(tmp_path: Path) -> None:
    old = _database(tmp_path / "old.db", 999)
    new = _database(tmp_path / "new.db", None)
    try:
        with old.engine.connect() as conn:
            assert _rows_per_statement(conn, 2, 4) == 128  # (999 - 2) // 4 = 249
            assert _rows_per_statement(conn, 1, 2) == 256  # (999 - 1) // 2 = 499
        with new.engine.connect() as conn:
            assert _rows_per_statement(conn, 2, 4) == _CHUNK_ROWS
    finally:
        old.dispose()
        new.dispose()


def test_a_failing_bulk_statement_raises_sqlalchemys_error(tmp_path: Path) -> None:
    """The bulk statements run on the sqlite3 connection itself; their errors still reach
    the ingest's retry logic as SQLAlchemy's IntegrityError, without the parameters."""
    from sqlalchemy.exc import IntegrityError

    from gate_service.db.results import _sqlite_values

    database = _database(tmp_path / "gate.db", None)
    try:
        with database.engine.begin() as conn:
            conn.exec_driver_sql(
                "INSERT INTO experiments (id, name, spec, spec_hash, created_at) "
                "VALUES (1, 'x', '{}', 'h', '2026-01-01')"
            )
            twice = [("m", "same-name"), ("m", "same-name")]
            with pytest.raises(IntegrityError) as caught:
                _sqlite_values(conn, "INSERT INTO entity_refs (experiment_id, kind, name) ", (1,), twice)
            assert "UNIQUE" in str(caught.value) and "same-name" not in str(caught.value)
    finally:
        database.dispose()
