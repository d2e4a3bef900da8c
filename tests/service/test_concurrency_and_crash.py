"""Many writers at once, and a server killed with SIGKILL mid-ingest, on SQLite and on
PostgreSQL (through the ``db_url`` / ``database`` fixtures)."""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from pathlib import Path

import httpx
import pytest
from sqlalchemy import create_engine, func, select

from gate_service.db.engine import Database
from gate_service.db.models import IngestBatchRow, ResultRecord
from tests.utils.factories import PAIRWISE
from tests.utils.load import batch_rows, post_many
from tests.utils.server import start_server, wait_until

EXP = PAIRWISE["name"]


def _worker_processes(pid: int) -> list[int]:
    """The uvicorn worker processes of the ``gate serve`` process ``pid`` (Linux /proc)."""
    children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    return [
        int(child)
        for child in children
        if b"spawn_main" in Path(f"/proc/{child}/cmdline").read_bytes()
    ]


@pytest.mark.slow
def test_eight_processes_posting_at_once_store_exactly_80000_rows(
    db_url: str, tmp_path: Path
) -> None:
    """On SQLite one server process; on PostgreSQL two worker processes (--workers 2),
    each with its share of the connections."""
    from gate_service.db.migrate import upgrade

    database = Database(db_url)
    upgrade(database.engine)
    postgres = not database.is_sqlite
    args = ("--workers", "2") if postgres else ()
    server = start_server(db_url, tmp_path / "server.log", args=args)
    try:
        if postgres:
            wait_until(
                lambda: len(_worker_processes(server.process.pid)) == 2,
                60,
                message="two uvicorn worker processes",
            )
        httpx.post(f"{server.url}/experiments", json=PAIRWISE).raise_for_status()
        start_at = time.time() + 2.0
        context = multiprocessing.get_context("spawn")
        with context.Pool(8) as pool:
            jobs = [
                pool.apply_async(post_many, (server.url, EXP, f"w{w}-", 10_000, 1_000, start_at))
                for w in range(8)
            ]
            reports = [job.get(timeout=600) for job in jobs]
        errors = [e for r in reports for e in r["errors"]]
        assert errors == []
        assert sum(r["inserted"] for r in reports) == 80_000
        with database.session() as session:
            assert session.scalar(select(func.count()).select_from(ResultRecord)) == 80_000
            assert session.scalar(select(func.count()).select_from(IngestBatchRow)) == 80
        log = (tmp_path / "server.log").read_text()
        assert "database is locked" not in log and "Traceback" not in log
    finally:
        server.stop()
        database.dispose()


@pytest.mark.slow
def test_sigkill_mid_ingest_leaves_no_partial_batch_and_keeps_acknowledged_ones(
    database: Database, tmp_path: Path
) -> None:
    _kill_mid_ingest(database.url, tmp_path / "server.log", workers=1)


@pytest.mark.slow
def test_sigkill_of_every_worker_on_postgres_mid_ingest(postgres_url: str, tmp_path: Path) -> None:
    """``--workers 2``: the supervisor and both workers die at once, as in a crash."""
    from gate_service.db.migrate import upgrade

    database = Database(postgres_url)
    upgrade(database.engine)
    database.dispose()
    _kill_mid_ingest(postgres_url, tmp_path / "server.log", workers=2)


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"


def _kill_mid_ingest(url: str, log: Path, *, workers: int) -> None:
    args = ("--workers", str(workers)) if workers > 1 else ()
    server = start_server(url, log, args=args)
    pids: list[int] = []
    if workers > 1:

        def all_workers() -> list[int]:
            found = _worker_processes(server.process.pid)
            return found if len(found) == workers else []

        pids = wait_until(all_workers, 60, message=f"{workers} uvicorn worker processes")
    httpx.post(f"{server.url}/experiments", json=PAIRWISE).raise_for_status()
    acknowledged: list[str] = []
    sent: list[str] = []
    stop = threading.Event()

    def writer(worker: int) -> None:
        with httpx.Client(base_url=server.url, timeout=30) as client:
            for n in range(10_000):
                if stop.is_set():
                    return
                run_id = f"k{worker}-{n}"
                sent.append(run_id)
                try:
                    answer = client.post(
                        f"/experiments/{EXP}/results",
                        json={"rows": batch_rows(f"{run_id}-", 0, 2_000, run_id)},
                    )
                except httpx.TransportError:
                    return
                if answer.status_code == 200:
                    acknowledged.append(run_id)

    threads = [threading.Thread(target=writer, args=(w,)) for w in range(3)]
    for thread in threads:
        thread.start()
    try:
        wait_until(
            lambda: len(acknowledged) >= 6,
            300,
            interval=0.01,
            message="6 acknowledged batches of 2,000 rows",
        )
    finally:
        # SIGKILL while the other writers' batches are in flight: the supervisor first (so
        # it cannot replace a worker), then every worker, as a crash of the machine would
        for pid in [server.process.pid, *pids]:
            os.kill(pid, signal.SIGKILL)
        server.kill()
        wait_until(lambda: not any(_alive(pid) for pid in pids), 30, message="the workers to die")
        stop.set()
        for thread in threads:
            thread.join(timeout=60)
    assert not any(thread.is_alive() for thread in threads), "a writer hung after the kill"

    restarted = start_server(url, log)
    try:
        engine = create_engine(url)
        with engine.connect() as conn:
            per_batch = dict(
                conn.execute(
                    select(IngestBatchRow.run_id, func.count(ResultRecord.id))
                    .join(ResultRecord, ResultRecord.batch_id == IngestBatchRow.id)
                    .group_by(IngestBatchRow.run_id)
                ).all()
            )
            total = conn.scalar(select(func.count()).select_from(ResultRecord))
        if url.startswith("sqlite"):
            with engine.connect() as conn:
                assert conn.exec_driver_sql("PRAGMA integrity_check").scalar() == "ok"
        assert set(acknowledged) <= set(per_batch), "an acknowledged batch was lost"
        assert all(count == 2_000 for count in per_batch.values()), "a partial batch survived"
        assert total == 2_000 * len(per_batch)
        engine.dispose()
        assert len(sent) > len(acknowledged)  # something really was in flight
        # and the restarted server accepts the lost batches when the producer retries
        missing = [r for r in sent if r not in per_batch][:2]
        for run_id in missing:
            answer = httpx.post(
                f"{restarted.url}/experiments/{EXP}/results",
                json={"rows": batch_rows(f"{run_id}-", 0, 2_000, run_id)},
                timeout=30,
            )
            assert answer.json() == {"inserted": 2_000, "duplicates": 0}
    finally:
        restarted.stop()


@pytest.mark.parametrize(("workers", "kept", "overflow"), [(1, 8, 32), (4, 8, 2), (40, 2, 0)])
def test_workers_share_the_connection_budget(
    db_url: str, workers: int, kept: int, overflow: int
) -> None:
    """N worker processes each hold at most GATE_DB_MAX_CONNECTIONS // N connections."""
    from gate_service.settings import Settings

    settings = Settings(database_url=db_url, workers=workers, db_max_connections=40)
    database = Database.from_settings(settings)
    try:
        pool = database.engine.pool
        assert (pool.size(), pool._max_overflow) == (kept, overflow)  # type: ignore[attr-defined]
    finally:
        database.dispose()
