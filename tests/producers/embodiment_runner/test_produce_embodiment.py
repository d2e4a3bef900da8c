"""``gate produce embodiment``: entities, expert statistics, resume, and the smoke plan."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import httpx
import pytest

from producers.embodiment import EmbodimentProducer
from producers.embodiment.producer import EXPERT, LOO, PAIRWISE
from producers.embodiment.sim.robots import ROBOT_NAMES
from tests.utils.paths import REPO
from tests.utils.server import LiveServer, wait_until


def produce(url: str, plan: str, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "gate_service.cli",
            "produce",
            "embodiment",
            "--plan",
            plan,
            "--url",
            url,
            "--quiet",
            *extra,
        ],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=dict(os.environ),
        timeout=900,
    )


def units(url: str, experiment: str) -> dict[str, object]:
    table: dict[str, object] = httpx.get(f"{url}/experiments/{experiment}/units", timeout=60).json()
    return table


def expert_plan(tmp_path: Path, bodies: object = "all") -> Path:
    path = tmp_path / "expert.json"
    path.write_text(
        json.dumps(
            {
                "name": "expert",
                "bodies": bodies,
                "experiments": {},
                "budget": {"base": "smoke", "n_eval": 10},
            }
        )
    )
    return path


def test_entities_and_expert_statistics_are_posted(live_server: LiveServer, tmp_path: Path) -> None:
    plan = expert_plan(tmp_path, ["ur5e", "go2", "g1"])
    done = produce(live_server.url, str(plan), "--workers", "1")
    assert done.returncode == 0, done.stderr
    bodies = httpx.get(f"{live_server.url}/entities/morphology").json()
    assert sorted(b["name"] for b in bodies) == sorted(ROBOT_NAMES)
    ur5e = next(b for b in bodies if b["name"] == "ur5e")["attributes"]
    assert ur5e["class"] == "arm" and ur5e["features"]["dof"] == 6
    assert len(ur5e["features"]) == len(ur5e["features_normalized"]) == 13
    table = units(live_server.url, EXPERT)
    assert table["n_units"] == 3
    for unit in table["units"]:  # type: ignore[union-attr]
        assert unit["measures"]["success"] >= 0.9 and unit["measures"]["n_eval"] == 10


@pytest.mark.slow
def test_a_killed_embodiment_run_resumes(live_server: LiveServer, tmp_path: Path) -> None:
    plan = expert_plan(tmp_path)
    command = [
        sys.executable,
        "-m",
        "gate_service.cli",
        "produce",
        "embodiment",
        "--plan",
        str(plan),
        "--url",
        live_server.url,
        "--quiet",
        "--workers",
        "1",
        "--batch-rows",
        "1",
    ]
    process = subprocess.Popen(command, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        wait_until(
            lambda: int(units(live_server.url, EXPERT)["n_rows"]) >= 4,  # type: ignore[call-overload]
            300,
            message="the run to store 4 expert rows",
            ignore=(httpx.HTTPError, KeyError),
        )
    finally:
        process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)
    partial = int(units(live_server.url, EXPERT)["n_rows"])  # type: ignore[arg-type]
    assert 0 < partial < 29
    resumed = produce(live_server.url, str(plan), "--workers", "2")
    assert resumed.returncode == 0, resumed.stderr
    # A POST the killed client had already sent may still commit after `partial` was
    # read, so the resumed run skips at least `partial` items, never fewer, and the
    # two runs together store each of the 29 items exactly once.
    counts = re.search(r"(\d+) items run, (\d+) skipped", resumed.stdout)
    assert counts is not None, resumed.stdout
    run, skipped = int(counts[1]), int(counts[2])
    assert run + skipped == 29 and partial <= skipped < 29, resumed.stdout
    table = units(live_server.url, EXPERT)
    assert (table["n_units"], table["n_rows"]) == (29, 29)


@pytest.mark.slow
def test_the_smoke_plan_posts_exactly_the_expected_units(live_server: LiveServer) -> None:
    producer = EmbodimentProducer()
    items = producer.work("smoke")
    done = produce(live_server.url, "smoke", "--workers", "2")
    assert done.returncode == 0, done.stderr
    bodies = sorted({i.unit["robot"] for i in items if i.experiment == EXPERT})
    pairs = {(s, t) for s in bodies for t in bodies if s != t}
    table = units(live_server.url, PAIRWISE)
    got = {(u["unit"]["source"], u["unit"]["target"]) for u in table["units"]}  # type: ignore[union-attr]
    assert got == pairs
    # the scratch success is the target's own: identical across its sources
    for target in bodies:
        scratch = {
            u["measures"]["success_scratch"]
            for u in table["units"]  # type: ignore[union-attr]
            if u["unit"]["target"] == target
        }
        assert len(scratch) == 1
    loo = units(live_server.url, LOO)
    assert sorted(u["unit"]["target"] for u in loo["units"]) == bodies  # type: ignore[union-attr]
    assert f"{len(items)} items run" in done.stdout
