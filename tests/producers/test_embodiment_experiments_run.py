"""The three new experiments end to end: ``gate produce embodiment --plan paper-smoke``
against a real server (real MuJoCo, tiny budgets), and the rows land under their keys."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import httpx
import pytest

from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from producers.embodiment.experiments import diversity
from producers.embodiment.producer import CAMPAIGN, DIVERSITY, PHASE_LOG_ENV, SAMEBODY
from tests.utils.paths import REPO
from tests.utils.server import start_server


@pytest.fixture(autouse=True)
def _models_from_menagerie_root(menagerie_root: Path | None) -> None:
    """The ``gate produce`` children inherit MENAGERIE_ROOT from this process."""


def produce(url: str, plan: str, phase_log: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "produce", "embodiment", "--plan", plan]
        + ["--url", url, "--quiet", "--workers", "2"],
        capture_output=True,
        text=True,
        cwd=REPO,
        env={**os.environ, PHASE_LOG_ENV: str(phase_log)},
        timeout=600,
    )
    assert done.returncode == 0, done.stderr


def rows(url: str, experiment: str) -> list[dict[str, Any]]:
    answer = httpx.get(f"{url}/experiments/{experiment}/results", timeout=60)
    answer.raise_for_status()
    body = answer.json()
    found: list[dict[str, Any]] = body["rows"] if isinstance(body, dict) else body
    return found


@pytest.fixture(scope="module")
def smoke_rows(tmp_path_factory: pytest.TempPathFactory) -> dict[str, list[dict[str, Any]]]:
    """One ``gate produce embodiment --plan paper-smoke`` (all three experiments, 16 items,
    2 workers) against a fresh SQLite server, and the rows it stored."""
    folder = tmp_path_factory.mktemp("paper-smoke")
    database = Database(f"sqlite:///{folder / 'gate.db'}")
    upgrade(database.engine)
    database.dispose()
    with start_server(database.url, folder / "server.log") as server:
        produce(server.url, "paper-smoke", folder / "phases.jsonl")
        found = {name: rows(server.url, name) for name in (CAMPAIGN, SAMEBODY, DIVERSITY)}
    found["phase_log"] = [json.loads(line) for line in (folder / "phases.jsonl").open()]
    return found


@pytest.mark.slow
def test_campaign_rows_land_under_their_keys(smoke_rows: dict[str, list[dict[str, Any]]]) -> None:
    got = smoke_rows[CAMPAIGN]
    assert sorted((r["unit"]["source"], r["unit"]["target"], r["replicate"]) for r in got) == [
        ("go2", "ur5e", 0),
        ("ur5e", "go2", 0),
    ]
    for row in got:
        m, c = row["measures"], row["covariates"]
        assert m["n_eval"] == 10
        assert m["transfer_gain"] == pytest.approx(m["success_transfer"] - m["success_scratch"])
        assert c["class_match"] is False and c["distance"] > 0
        assert {c["source_class"], c["target_class"]} == {"arm", "quadruped"}


@pytest.mark.slow
def test_samebody_rows_land_under_their_keys(smoke_rows: dict[str, list[dict[str, Any]]]) -> None:
    got = {(r["unit"]["source"], r["unit"]["target"]): r for r in smoke_rows[SAMEBODY]}
    assert set(got) == {("ur5e", "ur5e"), ("ur5e", "go2"), ("go2", "ur5e"), ("go2", "go2")}
    for (source, target), row in got.items():
        c = row["covariates"]
        assert row["replicate"] == 0
        assert c["same_body"] is (source == target)
        assert (c["distance"] == 0) is (source == target)
        assert c["target_class"] == ("arm" if target == "ur5e" else "quadruped")
    # the target's scratch arm is its own, whichever body the core came from
    for target in ("ur5e", "go2"):
        scratch = {r["measures"]["success_scratch"] for (_, t), r in got.items() if t == target}
        assert len(scratch) == 1
    # a campaign row is a pairwise row: the same pair at the same budget and seed agrees
    campaign = {(r["unit"]["source"], r["unit"]["target"]): r for r in smoke_rows[CAMPAIGN]}
    for pair, row in campaign.items():
        assert got[pair]["measures"] == row["measures"]


@pytest.mark.slow
def test_diversity_rows_land_under_their_keys(smoke_rows: dict[str, list[dict[str, Any]]]) -> None:
    got = {
        (
            r["unit"]["target"],
            r["unit"]["design"],
            r["unit"]["k"],
            r["unit"]["episodes_per_source"],
        ): r
        for r in smoke_rows[DIVERSITY]
    }
    cells = {
        ("controlled", "1", "6"),
        ("controlled", "3", "2"),
        ("uncontrolled", "1", "2"),
        ("uncontrolled", "3", "2"),
    }
    assert set(got) == {(t, *cell) for t in ("ur5e", "go2") for cell in cells}
    for (target, design, k, per_source), row in got.items():
        m, c = row["measures"], row["covariates"]
        assert row["replicate"] == 0
        assert m["total_episodes"] == int(k) * int(per_source) == c["t"]
        if design == "controlled":
            assert m["total_episodes"] == 6
        assert c["target_class"] == ("arm" if target == "ur5e" else "quadruped")
        assert m["transfer_gain"] == pytest.approx(m["success_fewshot"] - m["success_scratch"])
    for target in ("ur5e", "go2"):
        same = [r for key, r in got.items() if key[0] == target]
        assert len({r["measures"]["success_scratch"] for r in same}) == 1
        # the same sources and counts in both designs give the same row, whichever worker ran it
        twin = got[target, "controlled", "3", "2"], got[target, "uncontrolled", "3", "2"]
        assert twin[0]["measures"] == twin[1]["measures"]
    assert diversity.sources("ur5e", 0, 3)[:1] == diversity.sources("ur5e", 0, 1)


@pytest.mark.slow
def test_every_worker_logs_its_phases(smoke_rows: dict[str, list[dict[str, Any]]]) -> None:
    """EMBODIMENT_PHASE_LOG: one line per item (16 with the 2 expert rows), by worker."""
    log = smoke_rows["phase_log"]
    counts = Counter(line["experiment"] for line in log)
    assert counts == {"embodiment.expert.v1": 2, CAMPAIGN: 2, SAMEBODY: 4, DIVERSITY: 8}
    assert 1 <= len({line["pid"] for line in log}) <= 2
    last = log[-1]["phases"]
    assert last["evaluate"] > 0 and last["jit_compile"] > 0
