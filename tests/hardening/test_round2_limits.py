"""Issue 24, D4/D5 and D9: the claim time limit bounds the whole evaluation, ``gate
check`` follows it and never re-posts a claim blindly, and its errors are one line."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

import pytest
import yaml
from pydantic import TypeAdapter

from gate_service.db import experiments, results
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.verdicts import service as claim_service
from gate_service.verdicts.pool import EvaluationPool
from producers.client import GateClient
from producers.runner import run_producer
from schemas import ExperimentSpec
from schemas.claims import ClaimSpec
from tests.utils.paths import REPO
from tests.utils.server import start_server

SPEC = ExperimentSpec.model_validate(
    {
        "name": "many.reps.v1",
        "unit_keys": ["target"],
        "replicate_key": "seed",
        "measures": {"score": {"type": "real"}, "other": {"type": "real"}},
    }
)


def _fill(database: Database, units: int, reps: int) -> None:
    with database.session() as session:
        experiments.register(session, SPEC)
    for start in range(0, reps, 10_000 // units):
        chunk = range(start, min(reps, start + 10_000 // units))
        rows = [
            {
                "unit": {"target": f"t{u}"},
                "replicate": r,
                "measures": {
                    "score": (u * 7) % 11 / 10 + r % 3 / 100,
                    "other": u / 20 + r % 5 / 100,
                },
            }
            for u in range(units)
            for r in chunk
        ]
        with database.session() as session:
            results.ingest(session, SPEC.name, json.dumps({"rows": rows}).encode())


def test_reading_the_rows_counts_toward_the_time_limit(sqlite_url: str) -> None:
    """A cheap claim (20 units) on many replicate rows: their read and collapse alone
    take longer than a small limit, so it is stopped (inconclusive, saying so) and no verdict is stored; before,
    the read ran outside the limit and the verdict was stored."""
    database = Database(sqlite_url)
    upgrade(database.engine)
    _fill(database, units=20, reps=5_000)  # 100,000 rows of 20 units
    claim = TypeAdapter(ClaimSpec).validate_python(
        {
            "name": "slow-read",
            "kind": "association",
            "experiment": SPEC.name,
            "outcome": "score",
            "x": {"measure": "other"},
            "n_boot": 100,
        }
    )
    reads = []
    for _ in range(2):
        started = time.monotonic()
        claim_service.read_snapshot(database, claim)  # reads and collapses 100,000 rows
        reads.append(time.monotonic() - started)
    # a third of the read: the evaluation itself (20 units, 100 draws) takes far less
    pool = EvaluationPool(workers=1, queue=0, time_limit_s=min(reads) / 3)
    try:
        verdict = claim_service.submit(database, claim, pool)
    finally:
        pool.close()
    assert verdict.verdict == "inconclusive"  # type: ignore[union-attr]
    assert "stopped at the time limit" in verdict.reason  # type: ignore[union-attr]
    with database.session() as session:
        from gate_service.db import claims as claim_store

        stored = claim_store.latest(session, "slow-read")
        assert stored is not None
        assert claim_store.latest_verdict(session, stored.id) is None
    database.dispose()


CLAIM = {
    "name": "same-body",
    "kind": "contrast",
    "experiment": "synthetic.samebody.v1",
    "measures": ["gain_same", "gain_cross"],
    "direction": "greater",
    "n_boot": 1000,
    "seed": 0,
}


def _check(url: str, path: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "check", str(path), "--url", url, *extra],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=300,
    )


@pytest.mark.slow
def test_gate_check_follows_the_limit_and_never_reposts(tmp_path: Path) -> None:
    """/healthz states the limit; a claim whose answer does not come within gate check's
    wait (here forced short with --timeout) is looked up, not posted again: the server
    log shows one POST /claims, and gate check prints the verdict the server stored."""
    url = f"sqlite:///{tmp_path / 'gate.db'}"
    database = Database(url)
    upgrade(database.engine)
    database.dispose()
    with start_server(
        url, tmp_path / "server.log", log_level="info", GATE_CLAIM_TIME_LIMIT_S="120"
    ) as server:
        with GateClient(server.url) as client:
            assert client.health()["claim_time_limit_s"] == 120
            plan = tmp_path / "plan.json"
            plan.write_text(json.dumps({"samebody": {"seeds": 10}}))
            run_producer("synthetic", str(plan), client, workers=0, progress=False)
        path = tmp_path / "claims.yaml"
        path.write_text(yaml.safe_dump({"claims": [CLAIM]}))
        port = int(server.url.rsplit(":", 1)[1])
        with _CountingProxy(port) as proxy:
            # the first claim starts the evaluation workers: far longer than 0.2 s
            done = _check(proxy.url, path, "--timeout", "0.2")
        assert done.returncode == 0, done.stdout + done.stderr
        assert "same-body" in done.stdout and "Traceback" not in done.stderr
        assert proxy.posts == 1  # posted once, then looked up
        assert '"GET /claims/same-body/verdicts HTTP/1.1" 200' in server.log.read_text()


class _CountingProxy:
    """A loopback TCP relay to the server that counts the claim posts passing through."""

    def __init__(self, port: int) -> None:
        self.port = port
        self.posts = 0
        self._lock = threading.Lock()
        self._listener = socket.create_server(("127.0.0.1", 0))
        self.url = f"http://127.0.0.1:{self._listener.getsockname()[1]}"
        self._stop = False

    def __enter__(self) -> _CountingProxy:
        threading.Thread(target=self._accept, daemon=True).start()
        return self

    def __exit__(self, *_exc: object) -> None:
        self._stop = True
        self._listener.close()

    def _accept(self) -> None:
        while not self._stop:
            try:
                client, _ = self._listener.accept()
            except OSError:
                return
            upstream = socket.create_connection(("127.0.0.1", self.port))
            threading.Thread(target=self._pipe, args=(client, upstream, True), daemon=True).start()
            threading.Thread(target=self._pipe, args=(upstream, client, False), daemon=True).start()

    def _pipe(self, source: socket.socket, target: socket.socket, count: bool) -> None:
        try:
            while data := source.recv(65536):
                if count and b"POST /claims " in data:
                    with self._lock:
                        self.posts += data.count(b"POST /claims ")
                target.sendall(data)
        except OSError:
            pass
        finally:
            for end in (source, target):
                try:
                    end.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass


class _NotAGate(BaseHTTPRequestHandler):
    def _answer(self) -> None:
        body = b'{"status": "ok"}'
        self.send_response(200)
        self.send_header("content-type", "application/json")
        self.send_header("content-length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    do_GET = do_POST = _answer

    def log_message(self, *_args: Any) -> None:
        pass


def test_gate_check_errors_are_one_line(tmp_path: Path) -> None:
    path = tmp_path / "claims.yaml"
    path.write_text(yaml.safe_dump({"claims": [CLAIM]}))
    done = _check("http://[::1", path)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.strip().splitlines() == [
        "gate: error: --url 'http://[::1' is not a usable URL: Invalid port: ':1'"
    ]
    other = ThreadingHTTPServer(("127.0.0.1", 0), _NotAGate)
    thread = threading.Thread(target=other.serve_forever, daemon=True)
    thread.start()
    try:
        done = _check(f"http://127.0.0.1:{other.server_address[1]}", path)
    finally:
        other.shutdown()
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert "is not a verdict" in done.stderr
