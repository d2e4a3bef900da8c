"""``gate check``: one line per claim, exit codes 0 / 1 / 2, JUnit XML."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest
import yaml

from gate_service.cli.check import line
from producers.client import GateClient
from producers.runner import run_producer
from tests.utils.paths import REPO
from tests.utils.server import LiveServer


@pytest.fixture
def db_url(sqlite_url: str) -> str:
    return sqlite_url


@pytest.fixture
def server(live_server: LiveServer, tmp_path: Path) -> LiveServer:
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"pairwise": None, "diversity": None, "samebody": {"seeds": 10}}))
    with GateClient(live_server.url) as client:
        run_producer("synthetic", str(plan), client, workers=0, progress=False)
    return live_server


CLAIM = {
    "name": "same-body", "kind": "contrast", "experiment": "synthetic.samebody.v1",
    "measures": ["gain_same", "gain_cross"], "direction": "greater", "n_boot": 1000,
}


def check(url: str, path: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "check", str(path), "--url", url, *extra],
        capture_output=True, text=True, cwd=REPO, env=dict(os.environ), timeout=300,
    )


def write(path: Path, claims: list[dict[str, object]]) -> Path:
    path.write_text(yaml.safe_dump({"defaults": {"seed": 0}, "claims": claims}))
    return path


def test_expected_verdicts_exit_0_and_write_junit(server: LiveServer, tmp_path: Path) -> None:
    variance = {"name": "no-variance-claim", "kind": "contrast", "experiment": "synthetic.samebody.v1",
                "measures": ["gain_cross", "gain_same"], "direction": "greater", "expect": "fail",
                "n_boot": 1000}
    path = write(tmp_path / "claims.yaml", [{**CLAIM, "expect": "pass"}, variance])
    report = tmp_path / "report.xml"
    done = check(server.url, path, "--junit", str(report))
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 2 and lines[0].startswith("ok") and "same-body" in lines[0]
    assert "CI [" in lines[0] and "2 of 2 verdicts as expected" in done.stderr
    assert re.search(r"CI \[[^]]+\] +mde +\d\.\d{3} vs ", lines[0]), lines[0]
    suite = ET.parse(report).getroot()
    assert suite.get("tests") == "2" and suite.get("failures") == "0"
    assert [c.get("name") for c in suite.iter("testcase")] == ["same-body", "no-variance-claim"]


def test_the_line_shows_the_mde() -> None:
    verdict = {
        "claim": "c", "verdict": "pass", "estimate": 0.067, "ci": [0.041, 0.093],
        "strongest_baseline": None, "power": {"mde": 0.031}, "expect": "pass",
    }
    assert line(verdict, True) == (
        f"ok   {'c':<36} {'pass':<12} est  +0.067 CI {'[+0.041, +0.093]':<18} mde 0.031 "
        f"vs {'—':<13} expect pass"
    )
    undetectable = {**verdict, "power": {"mde": None}, "ci": None}
    assert " CI —                  mde     — vs " in line(undetectable, None)


def test_a_verdict_other_than_expected_exits_1(server: LiveServer, tmp_path: Path) -> None:
    path = write(tmp_path / "claims.yaml", [{**CLAIM, "expect": "fail"}])
    report = tmp_path / "report.xml"
    done = check(server.url, path, "--junit", str(report))
    assert done.returncode == 1
    assert done.stdout.startswith("FAIL") and "expect fail" in done.stdout
    failure = ET.parse(report).getroot().find("testcase/failure")
    assert failure is not None and "expected fail" in (failure.get("message") or "")


def test_no_expect_means_pass(server: LiveServer, tmp_path: Path) -> None:
    assert check(server.url, write(tmp_path / "c.yaml", [CLAIM])).returncode == 0


def test_invalid_file_connection_or_claim_exit_2(server: LiveServer, tmp_path: Path) -> None:
    broken = tmp_path / "broken.yaml"
    broken.write_text("claims: [unclosed")
    done = check(server.url, broken)
    assert done.returncode == 2 and "cannot read the claim file" in done.stderr
    bad = write(tmp_path / "bad.yaml", [{**CLAIM, "direction": "sideways"}])
    done = check(server.url, bad)
    assert done.returncode == 2 and "claim same-body: contrast.direction" in done.stderr
    refused = write(tmp_path / "refused.yaml", [{**CLAIM, "measures": ["gain_same", "nope"]}])
    done = check(server.url, refused)
    assert done.returncode == 2 and "422" in done.stderr
    done = check("http://127.0.0.1:9", write(tmp_path / "ok.yaml", [CLAIM]), "--retries", "0")
    assert done.returncode == 2 and "cannot reach" in done.stderr
    assert check(server.url, tmp_path / "missing.yaml").returncode == 2


def test_an_unwritable_junit_path_is_one_error_line(server: LiveServer, tmp_path: Path) -> None:
    path = write(tmp_path / "claims.yaml", [{**CLAIM, "expect": "pass"}])
    done = check(server.url, path, "--junit", "/proc/nope/x.xml")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stdout.startswith("ok")  # the claims were judged; only the report failed
    assert done.stderr.splitlines() == ["gate: error: /proc/nope/x.xml: No such file or directory"]


def test_the_url_comes_from_gate_url(server: LiveServer, tmp_path: Path) -> None:
    path = write(tmp_path / "claims.yaml", [CLAIM])
    done = subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "check", str(path)],
        capture_output=True, text=True, cwd=REPO, env={**os.environ, "GATE_URL": server.url},
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "1 of 1 verdicts as expected" in done.stderr


@pytest.mark.slow
def test_the_example_workflow_claim_file_holds_on_the_planted_plan(live_server: LiveServer) -> None:
    """What .github/workflows/gate.yml runs: the planted plan, then claims/synthetic.yaml."""
    with GateClient(live_server.url) as client:
        run_producer("synthetic", "planted", client, workers=2, progress=False)
    done = check(live_server.url, REPO / "claims" / "synthetic.yaml")
    assert done.returncode == 0, done.stdout + done.stderr
