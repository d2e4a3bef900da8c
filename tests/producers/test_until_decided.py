"""``gate produce --until-decided FILE`` against a real server (uvicorn on loopback):
the run stops once every claim of the file is final, the items left are not run and the
summary says why, and running the plan again resumes (and stops at once while the claims
stay decided)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import httpx
import yaml

from tests.utils.paths import REPO
from tests.utils.server import LiveServer

SEEDS = 200
CLAIM = {
    "name": "same-body-sequential",
    "kind": "contrast",
    "experiment": "synthetic.samebody.v1",
    "measures": ["gain_same", "gain_cross"],
    "direction": "greater",
    "n_boot": 1000,
    "plan": {"units": SEEDS},
    "sequential": {"looks": 10, "spending": "obrien_fleming"},
}


def produce(url: str, plan: Path, claims: Path) -> subprocess.CompletedProcess[str]:
    command = [
        sys.executable, "-m", "gate_service.cli", "produce", "synthetic", "--plan", str(plan),
        "--url", url, "--workers", "0", "--batch-rows", "20", "--quiet",
        "--until-decided", str(claims),
    ]  # fmt: skip
    return subprocess.run(command, capture_output=True, text=True, cwd=REPO, timeout=600)


def test_the_run_stops_once_every_claim_is_final(live_server: LiveServer, tmp_path: Path) -> None:
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"pairwise": None, "diversity": None, "samebody": {"seeds": SEEDS}}))
    claims = tmp_path / "claims.yaml"
    claims.write_text(yaml.safe_dump({"claims": [CLAIM]}))
    done = produce(live_server.url, plan, claims)
    assert done.returncode == 0, done.stdout + done.stderr
    stored = httpx.get(f"{live_server.url}/experiments/synthetic.samebody.v1/units").json()
    n = stored["n_units"]
    assert 20 <= n < SEEDS and n % 20 == 0  # stopped after a batch, well before the plan
    assert f"decided: {SEEDS - n} items not run: every claim of {claims} is final" in done.stdout
    verdict = httpx.get(f"{live_server.url}/claims/{CLAIM['name']}/verdicts").json()[0]
    assert verdict["verdict"] == "pass" and verdict["sequential"]["final"] is True
    assert verdict["sequential"]["rule"] == "group_sequential"
    assert verdict["sequential"]["information_fraction"] == n / SEEDS
    # each batch was one look (the first before any row: inconclusive, no look)
    looks = [
        v["sequential"]["look"]
        for v in httpx.get(f"{live_server.url}/claims/{CLAIM['name']}/verdicts").json()
        if v.get("sequential")
    ]
    assert looks == list(range(n // 20, 0, -1))
    # run again: it resumes, finds the claim decided, and runs nothing
    again = produce(live_server.url, plan, claims)
    assert again.returncode == 0, again.stdout + again.stderr
    assert "0 items run" in again.stdout and f"decided: {SEEDS - n} items not run" in again.stdout
