"""The committed full results under data/ against the paper's claims, through a real server.

A regression in the gate (a verdict that changes) or in the data (a file that no
longer loads or gives other verdicts) makes ``gate check`` exit non-zero here.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from gate_service.cli.demo import CLAIMS_FILE, load_data
from producers.client import GateClient
from tests.utils.paths import REPO
from tests.utils.server import LiveServer

DATA = REPO / "data"
#: every claim of claims/paper.yaml (a refused one counts: its refusal is expected)
EXPECTED_CLAIMS = 42


@pytest.fixture
def db_url(sqlite_url: str) -> str:
    return sqlite_url


def test_committed_data_give_the_expected_verdicts(live_server: LiveServer, tmp_path: Path) -> None:
    assert (DATA / "embodiment.pairwise.v1.csv").is_file(), "data/ must hold the full results"
    with GateClient(live_server.url) as client:
        load_data(client, DATA)
        pairwise = client.units("embodiment.pairwise.v1")
        loo = client.units("embodiment.loo.v1")
        campaign = client.units("embodiment.campaign.v1")
        samebody = client.units("embodiment.samebody.v1")
        diversity = client.units("embodiment.diversity.v1")
        graph = client.units("embodiment.graphpolicy.v1")
        locomotion = client.units("embodiment.locomotion.v1")
    assert pairwise["n_units"] == 812
    assert loo["n_units"] == 29 and loo["n_rows"] == 87
    assert campaign["n_units"] == 42 and campaign["n_rows"] == 126
    assert samebody["n_units"] == 9 and samebody["n_rows"] == 90
    assert diversity["n_units"] == 84 and diversity["n_rows"] == 210
    assert graph["n_units"] == 13 and graph["n_rows"] == 39
    assert locomotion["n_units"] == 12 and locomotion["n_rows"] == 36
    report = tmp_path / "report.xml"
    done = subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "check", str(CLAIMS_FILE),
         "--url", live_server.url, "--junit", str(report)],
        capture_output=True, text=True, cwd=REPO, env=dict(os.environ), timeout=900,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"{EXPECTED_CLAIMS} of {EXPECTED_CLAIMS} verdicts as expected" in done.stderr
    with GateClient(live_server.url) as client:
        distance = client.get("/claims/distance-beats-target-prior/verdicts", "history")[0]
        oracle = client.get("/claims/oracle-beats-class-bit/verdicts", "history")[0]
    baselines = {b["name"]: b for b in distance["baselines"]}
    # leave-one-pair-out, no outcome in its own prediction (0.558 when ties were averaged)
    assert baselines["target_prior"]["value"] == pytest.approx(0.5290, abs=1e-4)
    assert baselines["target_prior"]["cv"] == "leave_one_unit_out"
    assert distance["tests"]["cross_validation"]["baselines"] == "leave_one_unit_out"
    assert distance["strongest_baseline"] == "target_prior"
    assert "target_prior binds" in distance["reason"]
    assert distance["estimate"] == pytest.approx(0.4158 - 0.5290, abs=1e-4)
    # the class bit read with its held-out orientation: the bit itself
    classes = {b["name"]: b for b in oracle["baselines"]}
    assert classes["class_bit"]["value"] == pytest.approx(0.2230, abs=1e-4)
    assert oracle["strongest_baseline"] == "class_bit"
    with GateClient(live_server.url) as client:
        pairs = client.get("/claims/campaign-distance-beats-target-prior/verdicts", "history")[0]
        seeds = client.get("/claims/campaign-distance-seeds-as-units/verdicts", "history")[0]
        shared = client.get("/claims/campaign-distance-morphology-clusters/verdicts", "history")[0]
    # the independent-units rule: 126 pair-seed rows give a narrower interval than 42 pairs
    assert (pairs["n_units"], seeds["n_units"]) == (42, 126)
    assert seeds["unit_exception"] and seeds["unit"] == ["source", "target", "seed"]
    assert seeds["ci"][1] - seeds["ci"][0] < pairs["ci"][1] - pairs["ci"][0]
    assert shared["bootstrap"]["scheme"] == "shared" and shared["n_clusters"] == 7
    with GateClient(live_server.url) as client:
        fixed = client.get("/claims/diversity-at-fixed-volume/verdicts", "history")[0]
        flat = client.get("/claims/uncontrolled-curve-flatness/verdicts", "history")[0]
    # k = 6 against k = 1 at T = 60 over the seven held-out bodies, budgets checked equal
    assert fixed["n_units"] == 7 and fixed["tests"]["volume_control"]["budget"] == "total_episodes"
    assert flat["n_units"] == 7 and flat["tests"]["flatness"]["n_curves"] == 7
    assert flat["tests"]["flatness"]["allowance"] == pytest.approx(0.3333)
    with GateClient(live_server.url) as client:
        per_seed = client.get("/claims/samebody-per-seed/verdicts", "history")[0]
        per_body = client.get("/claims/samebody-per-morphology/verdicts", "history")[0]
    # the disclosed exception is on the verdict; at n = 3 the reason says why it cannot pass
    assert per_seed["n_units"] == 10 and per_seed["unit_exception"]
    assert per_seed["tests"]["sign_flip"]["exact"] is True and "t" in per_seed["tests"]
    assert per_body["n_units"] == 3
    assert per_body["tests"]["sign_flip"]["min_attainable_p"] == 0.25
    assert "no contrast of 3 pairs can pass" in per_body["reason"]
    with GateClient(live_server.url) as client:
        residual = client.get("/claims/pairwise-residual-distance/verdicts", "history")[0]
        best = client.get("/claims/within-arm-best-of-nine/verdicts", "history")[0]
    # the pair-interaction residual: target and source main effects fitted once, held fixed
    assert residual["tests"]["residualize"]["held_fixed"] is True
    assert residual["tests"]["residualize"]["n_parameters"] == 1 + 28 + 28
    assert residual["n_units"] == 812 and residual["bootstrap"]["scheme"] == "shared"
    assert residual["bootstrap"]["chosen_by"] == "design"
    # best of nine over the 14 arms, decided at the Bonferroni level 1 - 0.05 / 9
    selection = best["tests"]["selection"]
    assert best["n_units"] == 14 and selection["m"] == 9
    assert best["ci_level"] == pytest.approx(1 - 0.05 / 9)
    assert {c["label"] for c in selection["candidates"]} == {
        f"{model}-{features}" for model in ("ridge", "knn", "rf")
        for features in ("all13", "scalar9", "kinematic5")
    }


def test_demo_on_the_committed_data() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "demo", "--data", str(DATA)],
        capture_output=True, text=True, cwd=REPO, env=dict(os.environ), timeout=900,
    )
    assert done.returncode == 0, done.stderr
    assert "embodiment.pairwise.v1: 812 units from 812 rows" in done.stdout
    assert done.stdout.count("\nok   ") == EXPECTED_CLAIMS
