"""``gate import``: a CSV export loads into another service through the same validation."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import httpx
import pytest

from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from producers.client import GateClient
from producers.runner import run_producer
from producers.synthetic import EXPERIMENTS, PAIRWISE
from tests.utils.paths import REPO
from tests.utils.server import LiveServer, start_server


@pytest.fixture
def db_url(sqlite_url: str) -> str:
    return sqlite_url


def gate_import(url: str, path: Path, experiment: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "import", str(path), "--experiment",
         experiment, "--url", url],
        capture_output=True, text=True, cwd=REPO, env=dict(os.environ), timeout=300,
    )


def test_round_trip_through_csv(live_server: LiveServer, tmp_path: Path) -> None:
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"pairwise": {"n_bodies": 5, "seeds": 2}, "diversity": None,
                                "samebody": None}))
    with GateClient(live_server.url) as client:
        run_producer("synthetic", str(plan), client, workers=0, progress=False)
    csv_path = tmp_path / "pairwise.csv"
    csv_path.write_text(httpx.get(f"{live_server.url}/experiments/{PAIRWISE}/results",
                                  params={"format": "csv"}).text)
    other_url = f"sqlite:///{tmp_path / 'other.db'}"
    database = Database(other_url)
    upgrade(database.engine)
    database.dispose()
    other = start_server(other_url, tmp_path / "other.log")
    try:
        spec = next(e for e in EXPERIMENTS if e.name == PAIRWISE)
        httpx.post(f"{other.url}/experiments", json=spec.model_dump(mode="json")).raise_for_status()
        done = gate_import(other.url, csv_path, PAIRWISE)
        assert done.returncode == 0, done.stderr
        assert "40 rows to synthetic.pairwise.v1: 40 inserted, 0 duplicates" in done.stdout
        before = httpx.get(f"{live_server.url}/experiments/{PAIRWISE}/units").json()
        after = httpx.get(f"{other.url}/experiments/{PAIRWISE}/units").json()
        assert after == before  # same units, same values, same data hash
        again = gate_import(other.url, csv_path, PAIRWISE)
        assert "0 inserted, 40 duplicates" in again.stdout
        rows = httpx.get(f"{other.url}/experiments/{PAIRWISE}/results").json()["rows"]
        assert rows[0]["producer"]["name"] == "synthetic"

        bad = tmp_path / "bad.csv"
        lines = csv_path.read_text().splitlines()
        header = lines[0].split(",")
        cells = lines[1].split(",")
        cells[header.index("n_eval")] = "lots"
        bad.write_text("\n".join([lines[0], ",".join(cells)]) + "\n")
        done = gate_import(other.url, bad, PAIRWISE)
        assert done.returncode == 2 and "line 2, column 'n_eval'" in done.stderr
        cells[header.index("n_eval")] = "20"
        cells[header.index("success_transfer")] = "1.5"
        cells[header.index("source")] = "fresh"
        bad.write_text("\n".join([lines[0], ",".join(cells)]) + "\n")
        done = gate_import(other.url, bad, PAIRWISE)
        assert done.returncode == 2 and "422" in done.stderr and "success_transfer" in done.stderr
        assert httpx.get(f"{other.url}/experiments/{PAIRWISE}/units").json()["n_rows"] == 40
    finally:
        other.stop()


def test_missing_columns_and_files(live_server: LiveServer, tmp_path: Path) -> None:
    spec = next(e for e in EXPERIMENTS if e.name == PAIRWISE)
    httpx.post(f"{live_server.url}/experiments", json=spec.model_dump(mode="json")).raise_for_status()
    short = tmp_path / "short.csv"
    short.write_text("source,target\na,b\n")
    done = gate_import(live_server.url, short, PAIRWISE)
    assert done.returncode == 2 and "missing columns" in done.stderr
    done = gate_import(live_server.url, tmp_path / "nope.csv", PAIRWISE)
    assert done.returncode == 2 and "no such file" in done.stderr
    done = gate_import(live_server.url, short, "unknown.v1")
    assert done.returncode == 2 and "404" in done.stderr
