"""The producer runner against a real server: posting, resume, and clear failures."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
from collections import Counter
from pathlib import Path

import httpx
import pytest

from producers.client import GateClient, ServiceRefused
from producers.runner import run_producer
from producers.synthetic import DIVERSITY, PAIRWISE, SAMEBODY, SyntheticProducer
from tests.utils.paths import REPO
from tests.utils.server import LiveServer, start_server, wait_until


def counts(url: str, experiment: str) -> tuple[int, int]:
    table = httpx.get(f"{url}/experiments/{experiment}/units", timeout=30).json()
    return table["n_units"], table["n_rows"]


def test_smoke_plan_posts_exactly_the_planned_units(live_server: LiveServer) -> None:
    with GateClient(live_server.url) as client:
        summary = run_producer("synthetic", "smoke", client, workers=2, progress=False)
    items = SyntheticProducer().work("smoke")
    assert summary.items_total == summary.items_run == len(items) == 114
    assert summary.rows_posted == summary.inserted == 114 and summary.duplicates == 0
    assert counts(live_server.url, PAIRWISE) == (30, 60)  # 6 x 5 pairs, 2 seeds
    assert counts(live_server.url, DIVERSITY) == (12, 24)
    assert counts(live_server.url, SAMEBODY) == (6, 6)
    bodies = httpx.get(f"{live_server.url}/entities/synthetic_body").json()
    assert len(bodies) == 6 and {b["attributes"]["class"] for b in bodies} == {
        "arm",
        "quadruped",
        "humanoid",
    }
    rows = httpx.get(f"{live_server.url}/experiments/{SAMEBODY}/results").json()["rows"]
    assert {r["producer"]["run_id"] for r in rows} == {summary.run_id}

    with GateClient(live_server.url) as client:
        again = run_producer("synthetic", "smoke", client, workers=2, progress=False)
    assert (again.items_run, again.items_skipped, again.rows_posted) == (0, 114, 0)


def test_rows_are_deterministic_given_the_item(tmp_path: Path) -> None:
    producer = SyntheticProducer()
    items = producer.work("smoke")
    first = [producer.run(item) for item in items[::7]]
    second = [SyntheticProducer().run(item) for item in items[::7]]
    assert first == second


def test_progress_bar_reports_an_eta(live_server: LiveServer) -> None:
    stream = io.StringIO()
    with GateClient(live_server.url) as client:
        run_producer("synthetic", "smoke", client, workers=0, stream=stream)
    assert "114/114 items" in stream.getvalue() and "ETA" in stream.getvalue()
    # the first line comes at once, before any item ran (the bar ticks on its own)
    first = stream.getvalue().splitlines()[0]
    assert "0/114 items" in first and "starting (items run in this process)" in first, first


def _children(pid: int) -> list[int]:
    tasks = Path(f"/proc/{pid}/task")
    return [int(c) for t in tasks.iterdir() for c in (t / "children").read_text().split()]


def _produce(url: str, *extra: str, timeout: int = 300) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "produce", "synthetic", "--url", url, *extra],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=REPO,
        env=dict(os.environ),
    )


def _alive(pids: list[int]) -> list[int]:
    return [pid for pid in pids if Path(f"/proc/{pid}").exists()]


@pytest.mark.slow
def test_a_killed_run_resumes_with_no_duplicate_and_no_missing_unit(
    live_server: LiveServer,
) -> None:
    items = SyntheticProducer().work("null")
    planned = Counter(item.experiment for item in items)  # one row per item
    command = [
        sys.executable,
        "-m",
        "gate_service.cli",
        "produce",
        "synthetic",
        "--plan",
        "null",
        "--url",
        live_server.url,
        "--workers",
        "1",
        "--batch-rows",
        "2",
        "--quiet",
    ]
    process = subprocess.Popen(
        command, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        wait_until(
            lambda: counts(live_server.url, PAIRWISE)[1] >= 50,
            120,
            interval=0.02,
            message="the run to store 50 pairwise rows",
            ignore=(httpx.HTTPError, KeyError),
        )
        workers = _children(process.pid)
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=30)
    assert workers, "the run had no worker processes"
    wait_until(lambda: not _alive(workers), 20, interval=0.1, message="no orphaned pool workers")

    # A graceful stop lets the server finish any batch it was receiving when the run died,
    # so what the restarted server holds is final and the resumed run's counts are exact.
    # (uvicorn re-raises the SIGTERM it handled once shut down; -SIGKILL would mean it hung).
    live_server.stop()
    assert live_server.process.returncode in (0, -signal.SIGTERM), live_server.log.read_text()
    with start_server(live_server.database_url, live_server.log) as server:
        before = {name: counts(server.url, name)[1] for name in planned}
        assert before[PAIRWISE] >= 50
        stored = sum(before.values())
        rest = len(items) - stored
        resumed = _produce(server.url, "--plan", "null", "--workers", "2", "--quiet")
        assert resumed.returncode == 0, resumed.stderr
        assert f"{rest} items run, {stored} skipped (already stored)" in resumed.stdout
        assert f"{rest} rows posted ({rest} inserted, 0 duplicates)" in resumed.stdout
        assert {name: counts(server.url, name)[1] for name in planned} == dict(planned)
        assert counts(server.url, PAIRWISE)[0] == planned[PAIRWISE]
        keys = httpx.get(f"{server.url}/experiments/{PAIRWISE}/keys").json()["keys"]
    pairs = {(k["unit"]["source"], k["unit"]["target"]) for k in keys}
    assert len(keys) == len(pairs) == planned[PAIRWISE] == 29 * 28


def test_unreachable_service_is_one_line_and_nonzero() -> None:
    done = _produce("http://127.0.0.1:9", "--plan", "smoke", "--retries", "1", timeout=60)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "cannot reach http://127.0.0.1:9" in done.stderr
    assert "gave up after 2 attempts" in done.stderr


def test_unknown_producer_and_plan(live_server: LiveServer) -> None:
    unknown = subprocess.run(
        [
            sys.executable,
            "-m",
            "gate_service.cli",
            "produce",
            "nope",
            "--plan",
            "smoke",
            "--url",
            live_server.url,
        ],
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    assert unknown.returncode == 2 and "no producer named 'nope'" in unknown.stderr
    plan = _produce(live_server.url, "--plan", "nosuchplan")
    assert plan.returncode == 2 and "plan 'nosuchplan'" in plan.stderr


def test_a_service_refusing_the_rows_ends_the_run(live_server: LiveServer, tmp_path: Path) -> None:
    spec = SyntheticProducer().experiments()[0].model_dump(mode="json")
    spec["description"] = "someone else's experiment under this name"
    httpx.post(f"{live_server.url}/experiments", json=spec).raise_for_status()
    done = _produce(live_server.url, "--plan", "smoke")
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert "refused it (409)" in done.stderr
    with GateClient(live_server.url) as client, pytest.raises(ServiceRefused):
        run_producer("synthetic", "smoke", client, progress=False)


def test_plan_file(live_server: LiveServer, tmp_path: Path) -> None:
    plan = tmp_path / "tiny.json"
    plan.write_text(
        json.dumps({"pairwise": {"n_bodies": 3, "seeds": 1}, "diversity": None, "samebody": None})
    )
    done = _produce(live_server.url, "--plan", str(plan), "--quiet")
    assert done.returncode == 0, done.stderr
    assert "6 items run" in done.stdout
    assert counts(live_server.url, PAIRWISE) == (6, 6)
