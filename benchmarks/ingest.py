"""Ingestion throughput: the HTTP API vs a raw DBAPI insert of the same rows.

    python benchmarks/ingest.py [--rows 100000] [--batch 1000] [--rounds 3]
    python benchmarks/ingest.py --database postgresql://postgres@127.0.0.1:55432/postgres

SQLite (the default): both sides write into a fresh SQLite file migrated to the gate's
schema, with the gate's pragmas (WAL, synchronous=FULL, foreign keys), one transaction per
batch; the raw side is ``sqlite3`` ``executemany``.

PostgreSQL (``--database URL``, any database the URL's user may create databases beside):
each side gets a fresh database (``CREATE DATABASE bench_…``, dropped afterwards) migrated
to the gate's schema; the raw side is ``psycopg`` ``executemany`` and, separately, ``COPY``,
one transaction per batch.

The gate side goes through a real ``gate serve`` process, as deployed (``--in-thread``: the
product's ``BackgroundServer`` in a thread of this process instead, sharing one GIL with
the client); the request bodies are serialised before the clock starts. Measured: JSON
over loopback HTTP from this process's ``httpx`` client, the service's body guard, strict
validation against the experiment, duplicate/conflict checks, provenance records, entity
references, one transaction per batch. The raw side inserts rows already validated and
serialised (by the reference path, pydantic + ``validate_row``), outside the clock.
Each round runs both sides afresh; printed: rows/s of each, the ratio, the median over
rounds, and whether the gate stored exactly the rows the reference path made.
"""

from __future__ import annotations

import argparse
import json
import os
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import httpx
from sqlalchemy.engine import URL, make_url

from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.ingest import validate_batch
from gate_service.server import BackgroundServer
from gate_service.settings import Settings
from schemas import ExperimentSpec, ResultBatch

PAIRWISE: dict[str, Any] = {
    "name": "embodiment.pairwise.v1",
    "description": "frozen-core BC transfer over ordered cross-morphology pairs",
    "unit_keys": ["source", "target"],
    "replicate_key": "seed",
    "measures": {
        "success_transfer": {"type": "proportion", "trials": "n_eval"},
        "success_scratch": {"type": "proportion", "trials": "n_eval"},
        "transfer_gain": {"type": "real"},
        "n_eval": {"type": "count"},
    },
    "covariates": {"distance": "real", "class_match": "bool"},
    "entities": {"source": "morphology", "target": "morphology"},
}
GOAL_RATE, GOAL_RATIO = 50_000, 0.3
#: What the raw side stores; the gate side must store exactly these rows.
Stored = list[tuple[str, str, str, str]]
_STORED_SQL = (
    "SELECT unit_key, replicate, measures, covariates FROM results ORDER BY unit_key, replicate"
)


def row(source: str, target: str, seed: int, *, distance: float) -> dict[str, Any]:
    """One row of ``PAIRWISE`` (the shape of DESIGN §10's example batch)."""
    return {
        "unit": {"source": source, "target": target},
        "replicate": seed,
        "measures": {
            "success_transfer": 0.42,
            "success_scratch": 0.38,
            "transfer_gain": 0.42 - 0.38,
            "n_eval": 50,
        },
        "covariates": {"distance": distance, "class_match": True},
        "producer": {"name": "embodiment", "version": "0.1.0", "run_id": "r1"},
    }


def make_batches(n_rows: int, batch: int) -> list[list[dict[str, object]]]:
    rows = [row(f"s{i}", f"t{i % 29}", i % 3, distance=float(i % 97)) for i in range(n_rows)]
    return [rows[i : i + batch] for i in range(0, n_rows, batch)]


def reference_rows(batches: list[list[dict[str, object]]]) -> list[list[tuple[Any, ...]]]:
    """The rows as the reference path makes them, as (experiment, key..., batch) tuples."""
    spec = ExperimentSpec.model_validate(PAIRWISE)
    prepared = []
    for b in batches:
        canonical, errors = validate_batch(spec, ResultBatch.model_validate({"rows": b}).rows)
        assert not errors, errors
        prepared.append(
            [(1, r.unit_key, r.replicate, r.measures, r.covariates, 1) for r in canonical]
        )
    return prepared


@contextmanager
def gate_serve(url: str) -> Iterator[str]:
    """A real ``gate serve`` process (as deployed) on the store ``url``; yields its base URL."""
    env = {**os.environ, "GATE_DATABASE_URL": url}
    command = [sys.executable, "-m", "gate_service.cli", "serve", "--port", "0"]
    process = subprocess.Popen(
        [*command, "--log-level", "warning"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    assert process.stderr is not None
    try:
        deadline = time.monotonic() + 120
        base = None
        while base is None and time.monotonic() < deadline:
            line = process.stderr.readline().decode(errors="replace").strip()
            if line.startswith("gate: listening on "):
                base = line.removeprefix("gate: listening on ")
            elif not line and process.poll() is not None:
                break
        if base is None:
            raise RuntimeError(f"gate serve did not start on {url}")
        yield base
    finally:
        process.terminate()
        process.wait(timeout=30)


@contextmanager
def in_thread(url: str, database: Database) -> Iterator[str]:
    with BackgroundServer(Settings(database_url=url), database) as server:
        yield server.url


def through_api(
    url: str, batches: list[list[dict[str, object]]], *, thread: bool = False
) -> tuple[float, Stored]:
    """Seconds to POST every batch to a live gate on ``url`` (migrated here), and its rows."""
    database = Database(url)
    upgrade(database.engine)
    try:
        server = in_thread(url, database) if thread else gate_serve(url)
        with server as base, httpx.Client(base_url=base, timeout=120) as client:
            client.post("/experiments", json=PAIRWISE).raise_for_status()
            bodies = [json.dumps({"rows": b}).encode() for b in batches]
            started = time.perf_counter()
            for body in bodies:
                answer = client.post(
                    f"/experiments/{PAIRWISE['name']}/results",
                    content=body,
                    headers={"content-type": "application/json"},
                )
                answer.raise_for_status()
            elapsed = time.perf_counter() - started
        with database.engine.connect() as connection:
            stored = [tuple(r) for r in connection.exec_driver_sql(_STORED_SQL)]
        return elapsed, stored  # type: ignore[return-value]
    finally:
        database.dispose()


_SEED_ROWS = (
    "INSERT INTO experiments (id, name, spec, spec_hash, created_at) "
    "VALUES (1, 'x', '{}', 'h', '2026-01-01')",
    "INSERT INTO ingest_batches (id, experiment_id, request_id, producer_name, "
    "producer_version, run_id, n_rows, inserted, duplicates, received_at) "
    "VALUES (1, 1, 'r', 'p', '1', 'r', 0, 0, 0, '2026-01-01')",
)
_INSERT = (
    "INSERT INTO results (experiment_id, unit_key, replicate, measures, covariates, batch_id) "
    "VALUES ({m}, {m}, {m}, {m}, {m}, {m})"
)


def raw_sqlite(path: Path, prepared: list[list[tuple[Any, ...]]]) -> tuple[float, Stored]:
    database = Database(f"sqlite:///{path}")
    upgrade(database.engine)
    database.dispose()
    conn = sqlite3.connect(path, isolation_level=None)
    try:
        for pragma in ("journal_mode=WAL", "synchronous=FULL", "foreign_keys=ON"):
            conn.execute(f"PRAGMA {pragma}")
        for sql in _SEED_ROWS:
            conn.execute(sql)
        insert = _INSERT.format(m="?")
        started = time.perf_counter()
        for rows in prepared:
            conn.execute("BEGIN IMMEDIATE")
            conn.executemany(insert, rows)
            conn.execute("COMMIT")
        elapsed = time.perf_counter() - started
        return elapsed, conn.execute(_STORED_SQL).fetchall()
    finally:
        conn.close()


def _libpq(url: URL) -> str:
    return url.set(drivername="postgresql").render_as_string(hide_password=False)


@contextmanager
def fresh_postgres(admin_url: str) -> Iterator[URL]:
    """A new, empty database beside ``admin_url``'s, dropped on exit."""
    import psycopg

    admin = make_url(admin_url).set(drivername="postgresql+psycopg")
    name = f"bench_{uuid.uuid4().hex[:12]}"
    with psycopg.connect(_libpq(admin), autocommit=True) as conn:
        conn.execute(f'CREATE DATABASE "{name}"')
    try:
        yield admin.set(database=name)
    finally:
        with psycopg.connect(_libpq(admin), autocommit=True) as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


def raw_postgres(
    url: URL, prepared: list[list[tuple[Any, ...]]], *, copy: bool
) -> tuple[float, Stored]:
    import psycopg

    database = Database(url.render_as_string(hide_password=False))
    upgrade(database.engine)
    database.dispose()
    with psycopg.connect(_libpq(url)) as conn:
        for sql in _SEED_ROWS:
            conn.execute(sql)
        conn.commit()
        insert = _INSERT.format(m="%s")
        copy_sql = (
            "COPY results (experiment_id, unit_key, replicate, measures, covariates, batch_id) "
            "FROM STDIN"
        )
        started = time.perf_counter()
        for rows in prepared:
            with conn.cursor() as cursor:
                if copy:
                    with cursor.copy(copy_sql) as sink:
                        for record in rows:
                            sink.write_row(record)
                else:
                    cursor.executemany(insert, rows)
            conn.commit()
        elapsed = time.perf_counter() - started
        stored = [tuple(r) for r in conn.execute(_STORED_SQL).fetchall()]
        return elapsed, stored  # type: ignore[return-value]


def _same(label: str, gate: Stored, raw: Stored) -> bool:
    if gate == raw:
        return True
    print(f"  MISMATCH: the gate stored other rows than {label} ({len(gate)} vs {len(raw)})")
    return False


def run_sqlite(
    batches: list[list[dict[str, object]]], prepared: Any, *, thread: bool
) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        api, gate_rows = through_api(f"sqlite:///{Path(tmp) / 'api.db'}", batches, thread=thread)
        raw, raw_rows = raw_sqlite(Path(tmp) / "raw.db", prepared)
    _same("raw sqlite3", gate_rows, raw_rows)
    return {"gate HTTP API": api, "raw sqlite3 executemany": raw}


def run_postgres(
    admin_url: str, batches: list[list[dict[str, object]]], prepared: Any, *, thread: bool
) -> dict[str, float]:
    with fresh_postgres(admin_url) as url:
        api, gate_rows = through_api(
            url.render_as_string(hide_password=False), batches, thread=thread
        )
    with fresh_postgres(admin_url) as url:
        many, many_rows = raw_postgres(url, prepared, copy=False)
    with fresh_postgres(admin_url) as url:
        copy, copy_rows = raw_postgres(url, prepared, copy=True)
    _same("raw psycopg executemany", gate_rows, many_rows)
    _same("raw psycopg COPY", gate_rows, copy_rows)
    return {"gate HTTP API": api, "raw psycopg executemany": many, "raw psycopg COPY": copy}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=100_000)
    parser.add_argument("--batch", type=int, default=1_000)
    parser.add_argument("--rounds", type=int, default=3, help="fresh runs of both sides")
    parser.add_argument(
        "--database",
        default=None,
        help="a postgresql:// URL to measure PostgreSQL (default: SQLite files)",
    )
    parser.add_argument(
        "--in-thread",
        action="store_true",
        help="serve from a thread of this process (one GIL with the client) instead of a "
        "gate serve process",
    )
    args = parser.parse_args()
    batches = make_batches(args.rows, args.batch)
    prepared = reference_rows(batches)
    run: Callable[[], dict[str, float]]
    if args.database:
        admin_url = args.database
        what = f"PostgreSQL {make_url(admin_url).render_as_string(hide_password=True)}"

        def run() -> dict[str, float]:
            return run_postgres(admin_url, batches, prepared, thread=args.in_thread)
    else:
        what = "SQLite file, WAL, synchronous=FULL"

        def run() -> dict[str, float]:
            return run_sqlite(batches, prepared, thread=args.in_thread)

    where = "server in a thread of the client's process" if args.in_thread else "gate serve process"
    print(f"rows={args.rows} batch={args.batch} rounds={args.rounds} ({what}; {where})")
    rates: dict[str, list[float]] = {}
    for number in range(1, args.rounds + 1):
        times = run()
        print(f"round {number}:")
        for label, seconds in times.items():
            rates.setdefault(label, []).append(args.rows / seconds)
            print(f"  {label:<26} {seconds:8.2f} s {args.rows / seconds:12,.0f} rows/s")
        gate = args.rows / times["gate HTTP API"]
        for label, seconds in times.items():
            if label != "gate HTTP API":
                print(
                    f"  ratio gate/{label.removeprefix('raw ')} = {gate * seconds / args.rows:.3f}"
                )
    print(f"median of {args.rounds} rounds:")
    median = {label: statistics.median(values) for label, values in rates.items()}
    for label, rate in median.items():
        print(f"  {label:<26} {rate:12,.0f} rows/s")
    for label, rate in median.items():
        if label != "gate HTTP API":
            ratio = median["gate HTTP API"] / rate
            print(f"  ratio gate/{label.removeprefix('raw ')} = {ratio:.3f}")
    if not args.database:
        gate, ratio = (
            median["gate HTTP API"],
            median["gate HTTP API"] / median["raw sqlite3 executemany"],
        )
        met = gate >= GOAL_RATE and ratio >= GOAL_RATIO
        print(
            f"goal (issue 10): >= {GOAL_RATE:,} rows/s and >= {GOAL_RATIO} of raw: "
            f"{'met' if met else 'NOT met'} ({gate:,.0f} rows/s, {ratio:.3f})"
        )


if __name__ == "__main__":
    main()
