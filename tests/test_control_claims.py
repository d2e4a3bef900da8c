"""The committed control rows under data/ against claims/controls.yaml, through a real
server: the positive controls of issue 22 (paper 4.6) as ``gate check`` decides them."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from gate_service.cli.demo import load_data
from producers.client import GateClient
from tests.utils.paths import REPO
from tests.utils.server import LiveServer

DATA = REPO / "data"
CONTROLS = REPO / "claims" / "controls.yaml"


pytestmark = pytest.mark.slow  # loads every committed file into a live server (~100 s)


@pytest.fixture
def db_url(sqlite_url: str) -> str:
    return sqlite_url


def test_committed_controls_give_the_expected_verdicts(
    live_server: LiveServer, tmp_path: Path
) -> None:
    with GateClient(live_server.url) as client:
        load_data(client, DATA)
        control = client.units("embodiment.samebody.v2")
        humanoid = client.units("embodiment.samebody_humanoid.v1")
        quadruped = client.units("embodiment.samebody_quadruped.v2")
        dose = client.units("embodiment.samebody_dose.v1")
        later = [client.units(f"embodiment.samebody.v{v}") for v in (3, 4, 5, 6)]
    assert all(u["n_units"] == 9 and u["n_rows"] == 90 for u in later)
    assert control["n_units"] == 9 and control["n_rows"] == 90
    assert humanoid["n_units"] == 9 and humanoid["n_rows"] == 90
    assert quadruped["n_units"] == 9 and quadruped["n_rows"] == 90
    assert dose["n_units"] == 9 and dose["n_rows"] == 90
    done = subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "check", str(CONTROLS), "--url",
         live_server.url, "--junit", str(tmp_path / "report.xml")],
        capture_output=True, text=True, cwd=REPO, env=dict(os.environ), timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    assert "10 of 10 verdicts as expected" in done.stderr
