"""Ingestion throughput: the HTTP API vs a raw sqlite3 executemany of the same rows.

    python benchmarks/ingest.py [--rows 100000] [--batch 1000]

Both sides write into a fresh SQLite file migrated to the gate's schema, with the gate's
pragmas (WAL, synchronous=FULL, foreign keys), one transaction per batch. The gate side
goes through a real uvicorn server (the product's ``BackgroundServer``, in a thread of
this process; the request bodies are serialised before the clock starts): JSON over
loopback HTTP, strict validation against the experiment, duplicate/conflict checks,
provenance records. The raw side inserts already-serialised rows with ``executemany``.
Printed: rows/s for each, and the ratio.
"""

from __future__ import annotations

import argparse
import json
import sqlite3
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx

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


def through_api(directory: Path, batches: list[list[dict[str, object]]]) -> float:
    url = f"sqlite:///{directory / 'api.db'}"
    database = Database(url)
    upgrade(database.engine)
    try:
        with (
            BackgroundServer(Settings(database_url=url), database) as server,
            httpx.Client(base_url=server.url, timeout=120) as client,
        ):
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
            return time.perf_counter() - started
    finally:
        database.dispose()


def raw_sqlite(directory: Path, batches: list[list[dict[str, object]]]) -> float:
    url = f"sqlite:///{directory / 'raw.db'}"
    database = Database(url)
    upgrade(database.engine)
    database.dispose()
    spec = ExperimentSpec.model_validate(PAIRWISE)
    prepared = []
    for b in batches:
        canonical, _ = validate_batch(spec, ResultBatch.model_validate({"rows": b}).rows)
        prepared.append(
            [(1, r.unit_key, r.replicate, r.measures, r.covariates, 1) for r in canonical]
        )
    conn = sqlite3.connect(directory / "raw.db", isolation_level=None)
    for pragma in ("journal_mode=WAL", "synchronous=FULL", "foreign_keys=ON"):
        conn.execute(f"PRAGMA {pragma}")
    conn.execute("INSERT INTO experiments VALUES (1, 'x', '{}', 'h', '2026-01-01')")
    conn.execute(
        "INSERT INTO ingest_batches VALUES (1, 1, 'r', 'p', '1', 'r', 0, 0, 0, '2026-01-01')"
    )
    started = time.perf_counter()
    for rows in prepared:
        conn.execute("BEGIN IMMEDIATE")
        conn.executemany(
            "INSERT INTO results (experiment_id, unit_key, replicate, measures, covariates, "
            "batch_id) VALUES (?, ?, ?, ?, ?, ?)",
            rows,
        )
        conn.execute("COMMIT")
    elapsed = time.perf_counter() - started
    conn.close()
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=100_000)
    parser.add_argument("--batch", type=int, default=1_000)
    args = parser.parse_args()
    batches = make_batches(args.rows, args.batch)
    with tempfile.TemporaryDirectory() as tmp:
        api = through_api(Path(tmp), batches)
        raw = raw_sqlite(Path(tmp), batches)
    api_rate, raw_rate = args.rows / api, args.rows / raw
    print(f"rows={args.rows} batch={args.batch} (SQLite file, WAL, synchronous=FULL)")
    print(f"{'gate HTTP API':<28} {api:8.2f} s {api_rate:12,.0f} rows/s")
    print(f"{'raw sqlite3 executemany':<28} {raw:8.2f} s {raw_rate:12,.0f} rows/s")
    print(f"ratio api/raw = {api_rate / raw_rate:.3f}")


if __name__ == "__main__":
    main()
