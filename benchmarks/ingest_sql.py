"""The store's ingest SQL: its hand-written statements vs the same through SQLAlchemy Core.

    python benchmarks/ingest_sql.py [--rows 40000] [--batch 1000] [--rounds 3]
    python benchmarks/ingest_sql.py --database postgresql://postgres@127.0.0.1:55432/postgres

Issue 23 asked for one SQL path per dialect through SQLAlchemy Core unless a measured gap
of more than 20% said otherwise. This is the measurement. The same batches go through
``db.results.ingest`` in this process (no HTTP: the store's own share of a batch), into a
fresh database per side and round, once as the store is ("raw": multi-row VALUES
statements on the sqlite3 connection, one JSON-array statement on PostgreSQL) and once
with its five statements replaced by the Core forms below ("core"): the experiment lookup
a ``select``, the duplicate lookup a ``select ... in_()`` of the batch's units, the
provenance record ``insert().returning()``, the rows one ``executemany`` of
``insert(results)`` (``connection.execute(insert(table), rows)``), the entity references
an ``executemany`` of the dialect's ``insert().on_conflict_do_nothing()`` (PostgreSQL's
lookup takes the keys as one array, ``= ANY(:keys)``). The checks,
the transaction and the retry logic are the store's own on both sides, so the semantics
are the same: nothing stored is overwritten, a retried batch is all duplicates.

The sides alternate within each round (raw first in odd rounds, core first in even
ones). Printed per round: ms per batch of the whole ingest and of each statement, and
the ratio core/raw of the whole; then the medians, and whether both stored the same rows.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, cast

from sqlalchemy import Table, Text, any_, bindparam, insert, select
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Session

from benchmarks.ingest import PAIRWISE, fresh_postgres, make_batches
from gate_service.db import experiments, results
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.db.models import EntityRefRow, ExperimentRow, IngestBatchRow, ResultRecord
from gate_service.ingest import CanonicalRow
from schemas import ExperimentSpec

_RESULTS = cast(Table, ResultRecord.__table__)
_REFS = cast(Table, EntityRefRow.__table__)
_EXPERIMENTS = cast(Table, ExperimentRow.__table__)
_BATCHES = cast(Table, IngestBatchRow.__table__)
_SPEC_OF = select(_EXPERIMENTS.c.id, _EXPERIMENTS.c.spec).where(
    _EXPERIMENTS.c.name == bindparam("name")
)
_STORED_OF_UNITS = select(
    _RESULTS.c.unit_key, _RESULTS.c.replicate, _RESULTS.c.measures, _RESULTS.c.covariates
).where(
    _RESULTS.c.experiment_id == bindparam("experiment_id"),
    _RESULTS.c.unit_key.in_(bindparam("keys", expanding=True)),
)
#: PostgreSQL: the keys as one array parameter (``= ANY``), not an IN list of 1,000
#: parameters, whose plan cost ~20× the store's JSON-array lookup here
_STORED_OF_UNITS_PG = select(
    _RESULTS.c.unit_key, _RESULTS.c.replicate, _RESULTS.c.measures, _RESULTS.c.covariates
).where(
    _RESULTS.c.experiment_id == bindparam("experiment_id"),
    _RESULTS.c.unit_key == any_(bindparam("keys", type_=postgresql.ARRAY(Text))),
)
_RECORD_COLUMNS = (
    "experiment_id", "request_id", "producer_name", "producer_version", "run_id", "n_rows",
    "inserted", "duplicates", "received_at",
)
_INSERT_RECORD = insert(_BATCHES).returning(_BATCHES.c.id)
_RESULT_COLUMNS = ("unit_key", "replicate", "measures", "covariates")
_INSERT_RESULTS = insert(_RESULTS)


def core_experiment(session: Session, name: str) -> tuple[int, ExperimentSpec]:
    found = session.connection().execute(_SPEC_OF, {"name": name}).first()
    if found is None:
        experiments.require(session, name)
        raise AssertionError("unreachable")
    return found[0], ExperimentSpec.model_validate_json(found[1])


def core_stored_for_units(
    session: Session, experiment_id: int, unit_keys: Sequence[str]
) -> list[tuple[str, str, str, str]]:
    connection = session.connection()
    statement = _STORED_OF_UNITS_PG if connection.dialect.name == "postgresql" else _STORED_OF_UNITS
    found = connection.execute(
        statement, {"experiment_id": experiment_id, "keys": list(set(unit_keys))}
    )
    return [tuple(r) for r in found]


def core_record_batch(session: Session, values: tuple[Any, ...]) -> int:
    found = session.connection().execute(
        _INSERT_RECORD, dict(zip(_RECORD_COLUMNS, values, strict=True))
    )
    return int(found.scalar_one())


def core_insert_results(
    session: Session, experiment_id: int, batch_id: int, rows: Sequence[CanonicalRow]
) -> None:
    if not rows:
        return
    shared = {"experiment_id": experiment_id, "batch_id": batch_id}
    params = [dict(zip(_RESULT_COLUMNS, r, strict=False), **shared) for r in rows]
    session.connection().execute(_INSERT_RESULTS, params)


def core_insert_refs(session: Session, experiment_id: int, refs: list[tuple[str, str]]) -> None:
    if not refs:
        return
    connection = session.connection()
    dialect_insert = postgresql.insert if connection.dialect.name == "postgresql" else sqlite.insert
    connection.execute(
        dialect_insert(_REFS).on_conflict_do_nothing(),
        [{"experiment_id": experiment_id, "kind": kind, "name": name} for kind, name in refs],
    )


#: the store's statements and their Core forms
CORE: dict[str, Callable[..., Any]] = {
    "_experiment": core_experiment,
    "_stored_for_units": core_stored_for_units,
    "_record_batch": core_record_batch,
    "_insert_results": core_insert_results,
    "_insert_refs": core_insert_refs,
}


@contextmanager
def store_with(side: str, spent: dict[str, float]) -> Iterator[None]:
    """``db.results`` with the ``side``'s statements, each timed into ``spent``."""
    originals = {name: getattr(results, name) for name in CORE}
    chosen = CORE if side == "core" else originals

    def timed(name: str, function: Callable[..., Any]) -> Callable[..., Any]:
        def run(*args: Any, **kwargs: Any) -> Any:
            started = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                spent[name] = spent.get(name, 0.0) + time.perf_counter() - started

        return run

    for name, function in chosen.items():
        setattr(results, name, timed(name, function))
    try:
        yield
    finally:
        for name, function in originals.items():
            setattr(results, name, function)


_STORED_SQL = (
    "SELECT r.unit_key, r.replicate, r.measures, r.covariates, b.producer_name, b.n_rows "
    "FROM results r JOIN ingest_batches b ON b.id = r.batch_id ORDER BY r.id"
)


def one_side(url: str, side: str, bodies: list[bytes]) -> tuple[float, dict[str, float], Any]:
    """Seconds to ingest every body (then each again: all duplicates), the seconds of each
    statement, and what was stored (rows with provenance, entity references)."""
    database = Database(url)
    upgrade(database.engine)
    spec = ExperimentSpec.model_validate(PAIRWISE)
    spent: dict[str, float] = {}
    try:
        with database.session() as session:
            experiments.register(session, spec)
        with store_with(side, spent):
            started = time.perf_counter()
            for body in bodies:
                with database.session() as session:
                    answer = results.ingest(session, spec.name, body)
                    assert answer.duplicates == 0, answer
            elapsed = time.perf_counter() - started
            with database.session() as session:  # a retry stores nothing
                again = results.ingest(session, spec.name, bodies[0])
                assert again.inserted == 0, again
        with database.engine.connect() as connection:
            stored = [tuple(r) for r in connection.exec_driver_sql(_STORED_SQL)]
            refs = sorted(
                tuple(r) for r in connection.exec_driver_sql("SELECT kind, name FROM entity_refs")
            )
        return elapsed, spent, (stored, refs)
    finally:
        database.dispose()


@contextmanager
def fresh_url(admin_url: str | None) -> Iterator[str]:
    if admin_url is None:
        with tempfile.TemporaryDirectory() as tmp:
            yield f"sqlite:///{Path(tmp) / 'gate.db'}"
    else:
        with fresh_postgres(admin_url) as url:
            yield url.render_as_string(hide_password=False)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=40_000)
    parser.add_argument("--batch", type=int, default=1_000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--database", default=None, help="a postgresql:// URL (default: SQLite)")
    args = parser.parse_args()
    bodies = [json.dumps({"rows": b}).encode() for b in make_batches(args.rows, args.batch)]
    n = len(bodies)
    print(f"rows={args.rows} batch={args.batch} rounds={args.rounds} "
          f"({'PostgreSQL' if args.database else 'SQLite file'}; results.ingest in-process)")
    totals: dict[str, list[float]] = {"raw": [], "core": []}
    ratios, same = [], True
    for number in range(1, args.rounds + 1):
        order = ("raw", "core") if number % 2 else ("core", "raw")
        stored: dict[str, Any] = {}
        print(f"round {number}:")
        for side in order:
            with fresh_url(args.database) as url:
                elapsed, spent, stored[side] = one_side(url, side, bodies)
            totals[side].append(elapsed * 1000 / n)
            steps = ", ".join(f"{k.strip('_')} {v * 1000 / n:.2f}" for k, v in spent.items())
            print(f"  {side:<4} {elapsed * 1000 / n:7.2f} ms/batch  ({steps})")
        same = same and stored["raw"] == stored["core"]
        ratios.append(totals["core"][-1] / totals["raw"][-1])
        print(f"  time core/raw = {ratios[-1]:.3f}")
    print(f"median of {args.rounds} rounds: raw {statistics.median(totals['raw']):.2f} ms/batch, "
          f"core {statistics.median(totals['core']):.2f} ms/batch, "
          f"time core/raw = {statistics.median(ratios):.3f}")
    print("both sides stored the same rows, provenance and references: "
          + ("yes" if same else "NO"))
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    main()
