"""``gate produce --executor ray`` on a real two-node Ray cluster (head + one worker node
on loopback, started and stopped by the test): the same rows as the local pool, resume,
and a clean stop on SIGINT (issue 13 item 4).

Slow (3 min on 2 cores at a load of 2-5: the cluster starts in ~20 s, and each
embodiment run compiles its JAX functions once per worker process).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from producers.synthetic import SyntheticProducer
from tests.producers.ray_cluster import RayCluster, start_cluster
from tests.utils.paths import REPO
from tests.utils.server import LiveServer, start_server, wait_until

pytest.importorskip("ray", reason="the ray extra is not installed")
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def ray_cluster(
    tmp_path_factory: pytest.TempPathFactory, menagerie_root: Path | None
) -> Iterator[RayCluster]:
    log = tmp_path_factory.mktemp("ray") / "ray.log"
    env = {"MENAGERIE_ROOT": str(menagerie_root)} if menagerie_root else {}
    cluster = start_cluster(log, **env)
    try:
        yield cluster
    finally:
        cluster.stop()


@pytest.fixture
def other_server(tmp_path: Path) -> Iterator[LiveServer]:
    """A second service on its own new database, for the second executor's rows."""
    database = Database(f"sqlite:///{tmp_path / 'other.db'}")
    upgrade(database.engine)
    database.dispose()
    with start_server(database.url, tmp_path / "other.log") as server:
        yield server


def gate_produce(
    producer: str, url: str, *args: str, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "produce", producer, "--url", url, *args],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=REPO,
        env=env or dict(os.environ),
    )


def row_set(url: str) -> dict[str, set[str]]:
    """Every experiment's rows as canonical JSON, without the producer stamp (its run_id
    differs between runs by design)."""
    out: dict[str, set[str]] = {}
    for info in httpx.get(f"{url}/experiments", timeout=30).json():
        name = info["spec"]["name"]
        rows = httpx.get(f"{url}/experiments/{name}/results", timeout=30).json()["rows"]
        assert len(rows) == info["n_rows"]  # one page holds them all
        out[name] = {
            json.dumps({k: v for k, v in row.items() if k != "producer"}, sort_keys=True)
            for row in rows
        }
    return out


def test_the_smoke_plan_through_ray_gives_the_local_executors_rows(
    ray_cluster: RayCluster, live_server: LiveServer, other_server: LiveServer
) -> None:
    pytest.importorskip("mujoco")
    started = time.monotonic()
    local = gate_produce(
        "embodiment", live_server.url, "--plan", "smoke", "--workers", "2", "--quiet"
    )
    assert local.returncode == 0, local.stderr
    local_s = time.monotonic() - started
    through_ray = gate_produce(
        "embodiment",
        other_server.url,
        "--plan",
        "smoke",
        "--executor",
        "ray",
        "--ray-address",
        ray_cluster.address,
        "--quiet",
        env=ray_cluster.env,
    )
    assert through_ray.returncode == 0, through_ray.stderr
    ray_s = time.monotonic() - started - local_s
    assert "20 items run, 0 skipped" in local.stdout
    assert "20 items run, 0 skipped" in through_ray.stdout, through_ray.stdout
    expected, got = row_set(live_server.url), row_set(other_server.url)
    assert sorted(got) == sorted(expected) and sum(map(len, got.values())) == 20
    for experiment, rows in expected.items():
        assert got[experiment] == rows, experiment
    print(f"\nsmoke plan: local pool {local_s:.1f} s, ray {ray_s:.1f} s")


PHASES_THROUGH_RAY = """
import json, os, sys, threading, time
from producers.ray_executor import RayExecutor
from producers.synthetic import SyntheticProducer

items = list(SyntheticProducer().work("smoke"))[:3]
executor = RayExecutor(address=sys.argv[1], resources={})
seen = []
board_note = executor.phases.note
executor.phases.note = lambda w, i, p, a: (seen.append([w, i, p]), board_note(w, i, p, a))
try:
    done = [item.label() for item, _ in executor.map_unordered("synthetic", items, threading.Event())]
finally:
    executor.close()  # drains the last reports
print(json.dumps({"driver": os.getpid(), "items": [i.label() for i in items], "done": done,
                  "notes": seen, "running": executor.phases.running()}))
"""


def test_ray_tasks_report_their_phases_to_the_driver(ray_cluster: RayCluster) -> None:
    """The progress bar's phase view (issue 28 #8) through Ray: each task's phases reach
    the driver's PhaseBoard, as a local worker's cross its queue."""
    done = subprocess.run(
        [sys.executable, "-c", PHASES_THROUGH_RAY, ray_cluster.address],
        capture_output=True, text=True, timeout=600, cwd=REPO, env=ray_cluster.env,
    )
    assert done.returncode == 0, done.stderr
    got = json.loads(done.stdout.strip().splitlines()[-1])
    assert sorted(got["done"]) == sorted(got["items"])
    notes = got["notes"]
    assert notes and all(worker != got["driver"] for worker, _, _ in notes)
    for label in got["items"]:
        phases = [phase for _, item, phase in notes if item == label]
        # each item starts ("running"), may load the producer first, and ends ("")
        assert phases[0] == "running" and phases[-1] == "", (label, phases)
    assert any(phase == "loading producer synthetic" for _, _, phase in notes)
    assert got["running"] == []  # every item ended


def test_ray_resumes_and_stops_cleanly_on_sigint(
    ray_cluster: RayCluster, other_server: LiveServer, tmp_path: Path
) -> None:
    plan = tmp_path / "paced.json"
    plan.write_text(json.dumps({"base": "null", "pace_s": 0.05}))
    n_items = len(SyntheticProducer().work(str(plan)))
    ray_args = ["--executor", "ray", "--ray-address", ray_cluster.address]
    command = [sys.executable, "-m", "gate_service.cli", "produce", "synthetic"]
    command += ["--url", other_server.url, "--plan", str(plan), "--quiet", *ray_args]
    process = subprocess.Popen(
        command,
        cwd=REPO,
        env=ray_cluster.env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )

    def stored() -> int:
        infos = httpx.get(f"{other_server.url}/experiments", timeout=30).json()
        return sum(int(info["n_rows"]) for info in infos)

    try:
        seen = wait_until(
            stored, 180, message="the Ray run's first rows", ignore=(httpx.HTTPError,)
        )
        os.killpg(process.pid, signal.SIGINT)  # Ctrl-C: the driver's whole process group
        signalled = time.monotonic()
        out, err = process.communicate(timeout=60)
        took = time.monotonic() - signalled
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 130, err
    assert took < 10, f"the interrupted Ray run took {took:.1f} s to end"
    found = re.search(r"interrupted: (\d+) items stored; run again to resume", out)
    assert found is not None, (out, err[-3000:])
    assert stored() == int(found[1]) >= seen

    resumed = gate_produce(
        "synthetic", other_server.url, "--plan", "null", "--quiet", *ray_args, env=ray_cluster.env
    )
    assert resumed.returncode == 0, resumed.stderr
    rest = n_items - int(found[1])
    assert f"{rest} items run, {found[1]} skipped (already stored)" in resumed.stdout
    assert stored() == n_items
