"""A claim reads its own experiment and entities; the dashboard reads stored states.

Counted, not timed: the SQL statements a call sends and the work SQLite does for
them (virtual-machine steps, through the connection's progress handler). Growing
the store with other experiments, entities and claims must not change either for
``POST /claims`` on one experiment, and the dashboard's statements stay a constant
few whatever it lists, with nothing re-evaluated.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from sqlalchemy import event

from benchmarks.store_scale import MEASURED, add_experiment, claim, populate
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.verdicts import board, service
from gate_service.verdicts.service import CLAIM

STEP = 100  # VM instructions per progress-handler call


@dataclass
class Work:
    statements: int = 0
    steps: int = 0


@contextmanager
def counted(database: Database) -> Iterator[Work]:
    """Count the statements and SQLite VM steps of everything run inside the block."""
    work = Work()

    def count_statement(*_: Any) -> None:
        work.statements += 1

    def tick() -> int:
        work.steps += STEP
        return 0

    def on_checkout(dbapi_connection: Any, *_: Any) -> None:
        dbapi_connection.set_progress_handler(tick, STEP)

    def on_checkin(dbapi_connection: Any, *_: Any) -> None:
        dbapi_connection.set_progress_handler(None, STEP)

    database.dispose()  # every connection checked out from here on is counted
    event.listen(database.engine, "before_cursor_execute", count_statement)
    event.listen(database.engine, "checkout", on_checkout)
    event.listen(database.engine, "checkin", on_checkin)
    try:
        yield work
    finally:
        event.remove(database.engine, "before_cursor_execute", count_statement)
        event.remove(database.engine, "checkout", on_checkout)
        event.remove(database.engine, "checkin", on_checkin)
        database.dispose()


@pytest.fixture
def store(tmp_path: Path) -> Iterator[Database]:
    database = Database(f"sqlite:///{tmp_path / 'scale.db'}")
    upgrade(database.engine)
    add_experiment(database, MEASURED, np.random.default_rng(0))
    yield database
    database.dispose()


def _post(database: Database, name: str) -> Any:
    return service.submit(database, CLAIM.validate_python(claim(name, MEASURED, 200)))


def _work(database: Database, call: Callable[[], Any]) -> Work:
    with counted(database) as work:
        call()
    return work


def test_a_claim_reads_the_same_whatever_else_the_store_holds(store: Database) -> None:
    _post(store, "warm-up")  # loads the evaluators, so both counts below are of the store
    small = _work(store, lambda: _post(store, "on-a-small-store"))
    populate(store, 12, n_boot=100)  # 12 more experiments, 480 more entities, 12 claims
    large = _work(store, lambda: _post(store, "on-a-larger-store"))
    assert large.statements == small.statements, (large, small)
    # the VM steps of index seeks do not depend on how much else the tables hold; allow
    # a few hundred for B-tree depth and SQLite's own bookkeeping, far below what reading
    # 480 other entities or 12 other experiments' rows costs (tens of thousands)
    assert abs(large.steps - small.steps) <= 1_000, (large, small)


def test_reading_other_experiments_would_be_seen(store: Database) -> None:
    """The measure above is sensitive: a read of every entity of the kind is visible."""
    from gate_service.db import entities

    populate(store, 12, n_boot=100)

    def read_all() -> None:
        with store.session() as session:
            entities.attributes_by_name(session, "scale_body")

    def read_own() -> None:
        from gate_service.db import claims as claim_store

        with store.session() as session:
            claim_store.experiment_entities(session, MEASURED, {"scale_body"})

    assert _work(store, read_all).steps > 10 * _work(store, read_own).steps


def test_the_dashboard_reads_stored_states_only(
    store: Database, monkeypatch: pytest.MonkeyPatch
) -> None:
    populate(store, 3, n_boot=100)
    few = _work(store, lambda: board.dashboard(store))
    populate(store, 9, n_boot=100, start=3)
    _post(store, "measured")

    def no_evaluation(*_: Any) -> Any:
        raise AssertionError("the dashboard evaluated a claim")

    monkeypatch.setattr("gate_service.claims.evaluate_claim", no_evaluation)
    with counted(store) as many:
        shown = board.dashboard(store)
    assert len(shown.verdicts) == 13 and not any(v.stale for v in shown.verdicts)
    # a constant number of statements (one per query, not one per claim or experiment)
    assert many.statements == few.statements, (many, few)
    with counted(store) as own:
        one = board.dashboard(store, experiment=MEASURED)
    assert [v.claim for v in one.verdicts] == ["measured"]
    assert own.steps * 3 < many.steps, (own, many)  # one experiment's claims, not all


def test_verdicts_stored_before_the_change_stay_current_after_the_migration(
    tmp_path: Path,
) -> None:
    """0005 rewrites a verdict's state stored in the old form (every entity of the kinds)
    into the new one (the entities the rows name) when it was current, and only then."""
    from sqlalchemy import select, update

    from gate_service.db.models import EntityRow, VerdictRow
    from gate_service.hashing import sha256_text

    database = Database(f"sqlite:///{tmp_path / 'old.db'}")
    upgrade(database.engine, "0004")
    add_experiment(database, MEASURED, np.random.default_rng(0))
    _post(database, "current")
    _post(database, "stale")
    with database.session() as session:
        versions = session.execute(
            select(EntityRow.kind, EntityRow.name, EntityRow.version).order_by(
                EntityRow.kind, EntityRow.name
            )
        ).all()
        every = sha256_text(";".join(f"{k}/{n}@{v}" for k, n, v in versions))
        ids = list(session.scalars(select(VerdictRow.id).order_by(VerdictRow.id)))
        for verdict_id, rows in zip(ids, (40, 39), strict=True):  # the second: older data
            session.execute(
                update(VerdictRow)
                .where(VerdictRow.id == verdict_id)
                .values(data_state=f"rows={rows};entities={every}")
            )
        session.commit()
    upgrade(database.engine)
    stale = {v.claim: v.stale for v in board.dashboard(database).verdicts}
    assert stale == {"current": False, "stale": True}
    database.dispose()
