"""The locomotion (paper §4.5) and graph-policy (§4.7) experiments end to end:
``gate produce embodiment --plan locomotion-smoke`` and ``--plan graphpolicy-smoke``
against one real server (real MuJoCo, tiny budgets), and the rows land under their keys."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import httpx
import pytest

from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from producers.embodiment.producer import GRAPHPOLICY, LOCOMOTION, LOCOMOTION_EXPERT
from producers.embodiment.tasks.locomotion.task import make_task
from tests.utils.paths import REPO
from tests.utils.server import start_server


@pytest.fixture(autouse=True)
def _models_from_menagerie_root(menagerie_root: Path | None) -> None:
    """The ``gate produce`` children inherit MENAGERIE_ROOT from this process."""


def produce(url: str, plan: str) -> str:
    done = subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "produce", "embodiment", "--plan", plan]
        + ["--url", url, "--workers", "2"],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=dict(os.environ),
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout + done.stderr


def rows(url: str, experiment: str) -> list[dict[str, Any]]:
    answer = httpx.get(f"{url}/experiments/{experiment}/results", timeout=60)
    answer.raise_for_status()
    body = answer.json()
    found: list[dict[str, Any]] = body["rows"] if isinstance(body, dict) else body
    return found


@pytest.fixture(scope="module")
def stored(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """Both smoke plans against one fresh SQLite server, the rows stored, and what a second
    run of the locomotion plan printed."""
    folder = tmp_path_factory.mktemp("issue14-smoke")
    database = Database(f"sqlite:///{folder / 'gate.db'}")
    upgrade(database.engine)
    database.dispose()
    with start_server(database.url, folder / "server.log") as server:
        produce(server.url, "locomotion-smoke")
        produce(server.url, "graphpolicy-smoke")
        found: dict[str, Any] = {
            name: rows(server.url, name) for name in (LOCOMOTION, LOCOMOTION_EXPERT, GRAPHPOLICY)
        }
        found["rerun"] = produce(server.url, "locomotion-smoke")
    return found


@pytest.mark.slow
def test_locomotion_rows_are_the_two_ordered_pairs(stored: dict[str, Any]) -> None:
    got = stored[LOCOMOTION]
    assert sorted((r["unit"]["source"], r["unit"]["target"], r["replicate"]) for r in got) == [
        ("go2", "unitree_a1", 0),
        ("unitree_a1", "go2", 0),
    ]
    for row in got:
        m, c = row["measures"], row["covariates"]
        assert m["n_eval"] == 10
        for name in ("success_transfer", "success_scratch"):
            assert 0.0 <= m[name] <= 1.0 and (m[name] * 10) == pytest.approx(round(m[name] * 10))
        assert m["transfer_gain"] == pytest.approx(m["success_transfer"] - m["success_scratch"])
        assert c["class_match"] is True and c["distance"] > 0
        assert c["source_class"] == c["target_class"] == "quadruped"


@pytest.mark.slow
def test_the_locomotion_expert_is_recorded_per_body(stored: dict[str, Any]) -> None:
    got = {r["unit"]["robot"]: r["measures"] for r in stored[LOCOMOTION_EXPERT]}
    assert sorted(got) == ["go2", "unitree_a1"]
    for robot, measures in got.items():
        # locomotion.v2: the radius is the task's tolerance in the body's standing heights
        radius = make_task(robot).success_radius
        assert measures["n_eval"] == 10 and measures["success_radius"] == pytest.approx(radius)
        # the expert walks to the target (docs/locomotion.md: 1.00 on both over 50 episodes)
        assert measures["success"] >= 0.8
        assert measures["mean_final_distance"] < radius


@pytest.mark.slow
def test_graph_policy_rows_hold_each_arm_out_once(stored: dict[str, Any]) -> None:
    got = {r["unit"]["heldout"]: r for r in stored[GRAPHPOLICY]}
    assert sorted(got) == ["panda", "robotstudio_so101", "ur5e"]
    for row in got.values():
        m, c = row["measures"], row["covariates"]
        assert row["replicate"] == 0 and m["n_eval"] == 10
        assert 0.0 <= m["success_zero_shot"] <= 1.0
        assert m["success_baseline"] == 0.0  # no encoder exists for an unseen arm
        assert 0 < c["nn_distance"] <= c["mean_distance"]
        assert c["target_class"] == "arm"


@pytest.mark.slow
def test_a_second_run_skips_every_stored_item(stored: dict[str, Any]) -> None:
    assert "0 items run" in stored["rerun"]
