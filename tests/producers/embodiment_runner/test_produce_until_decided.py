"""``gate produce embodiment --until-decided FILE`` against a real server (uvicorn on
loopback) with real MuJoCo (models from MENAGERIE_ROOT; no skip: a missing model fails).

The cheapest work the producer has: a plan of expert items only (the reach task's IK
expert, 10 episodes per body, about 0.1 s each), one per body of the suite. The claim
file holds one contrast under the open-ended default (neither ``plan`` nor
``sequential``): the expert ends inside its tolerance, paired by body. After the first
batch of 8 bodies the exact sign-flip p is 2/2^8 = 0.0078, below look 1's level
6 x 0.05 / pi^2 = 0.0304, so the pass is final there and the other bodies are not run.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import httpx
import pytest
import yaml

from producers.embodiment.producer import EXPERT
from producers.embodiment.sim.robots import ROBOT_NAMES
from tests.utils.paths import REPO
from tests.utils.server import LiveServer

BATCH = 8
CLAIM = {
    "name": "expert-within-tolerance",
    "kind": "contrast",
    "experiment": EXPERT,
    "hypothesis": "the reach task's IK expert ends inside the task's tolerance",
    "measures": ["tolerance", "mean_final_distance"],
    "direction": "greater",
    "n_boot": 1000,
}


def produce(url: str, plan: Path, claims: Path) -> subprocess.CompletedProcess[str]:
    command = [
        sys.executable, "-m", "gate_service.cli", "produce", "embodiment", "--plan", str(plan),
        "--url", url, "--workers", "0", "--batch-rows", str(BATCH), "--quiet",
        "--until-decided", str(claims),
    ]  # fmt: skip
    return subprocess.run(
        command, capture_output=True, text=True, cwd=REPO, env=dict(os.environ), timeout=600
    )


@pytest.mark.slow  # 32 s on the shared 2-core machine: two gate produce runs and a server
def test_an_embodiment_run_stops_once_its_claim_is_final(
    live_server: LiveServer, tmp_path: Path
) -> None:
    plan = tmp_path / "expert.json"
    plan.write_text(
        json.dumps({"name": "expert", "bodies": "all", "experiments": {}, "budget": "smoke"})
    )
    claims = tmp_path / "claims.yaml"
    claims.write_text(yaml.safe_dump({"claims": [CLAIM]}))
    total = len(ROBOT_NAMES)
    done = produce(live_server.url, plan, claims)
    assert done.returncode == 0, done.stdout + done.stderr
    table = httpx.get(f"{live_server.url}/experiments/{EXPERT}/units", timeout=60).json()
    assert table["n_units"] == BATCH  # one batch, then stopped: the rest not run
    assert f"{BATCH} items run, 0 skipped" in done.stdout, done.stdout
    assert (
        f"decided: {total - BATCH} items not run: every claim of {claims} is final "
        f"({CLAIM['name']} pass at look 1)" in done.stdout
    ), done.stdout
    history = httpx.get(f"{live_server.url}/claims/{CLAIM['name']}/verdicts").json()
    verdict = history[0]
    assert verdict["verdict"] == "pass" and verdict["n_units"] == BATCH
    look = verdict["sequential"]
    assert look["rule"] == "open_ended" and look["final"] is True and look["look"] == 1
    assert abs(look["look_alpha"] - 6 * 0.05 / 3.141592653589793**2) < 1e-9
    # run again: it resumes (the 8 stored bodies skipped), finds the claim decided on the
    # same data (no new look) and runs nothing
    again = produce(live_server.url, plan, claims)
    assert again.returncode == 0, again.stdout + again.stderr
    assert f"0 items run, {BATCH} skipped" in again.stdout, again.stdout
    assert f"decided: {total - BATCH} items not run" in again.stdout, again.stdout
    table = httpx.get(f"{live_server.url}/experiments/{EXPERT}/units", timeout=60).json()
    assert table["n_units"] == BATCH
    looks = [
        v["sequential"]["look"]
        for v in httpx.get(f"{live_server.url}/claims/{CLAIM['name']}/verdicts").json()
        if v.get("sequential", {}).get("counted")
    ]
    assert looks == [1]
