"""`gate_client.Gate` and its CLI (`gate experiment register`, `gate import
--experiment-file`) against a real `gate serve` on loopback and a real SQLite file."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import httpx
import pandas as pd
import pytest

from gate_client import Gate, RowError, ServiceRefused
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from schemas import ExperimentSpec, IngestResponse, ResultRow, Verdict
from tests.utils.paths import REPO
from tests.utils.server import LiveServer, start_server

SPEC = {
    "name": "client.policies.v1",
    "unit_keys": ["task"],
    "replicate_key": "seed",
    "measures": {
        "success_new": {"type": "proportion"},
        "success_old": {"type": "proportion"},
        "episodes": {"type": "count"},
    },
    "covariates": {"hard": "bool", "family": "category"},
}


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    folder = tmp_path_factory.mktemp("client")
    url = f"sqlite:///{folder / 'gate.db'}"
    database = Database(url)
    upgrade(database.engine)
    database.dispose()
    with start_server(url, folder / "server.log") as live:
        yield live


def frame(tasks: int, *, prefix: str = "t", shift: float = 0.1) -> pd.DataFrame:
    """Hand-made rows: task i's old success is 0.3 + 0.02 i, the new one shift + 0.01 (i
    mod 3) above, each seed 0.01 apart (numpy scalars, as a DataFrame holds them)."""
    lines = [
        {
            "task": f"{prefix}{i}",
            "seed": s,
            "success_new": 0.3 + 0.02 * i + shift + 0.01 * (i % 3) + 0.01 * s,
            "success_old": 0.3 + 0.02 * i + 0.01 * s,
            "episodes": 20,
            "hard": i % 2 == 0,
            "family": "reach" if i < tasks // 2 else "push",
        }
        for i in range(tasks)
        for s in range(2)
    ]
    return pd.DataFrame(lines)


def test_register_post_a_dataframe_claim_and_read_verdicts(server: LiveServer) -> None:
    with Gate(server.url) as g:
        info = g.register(SPEC)
        assert info.spec == ExperimentSpec.model_validate(SPEC) and info.n_rows == 0
        assert g.register(SPEC).spec_hash == info.spec_hash  # the same spec again: a no-op
        answer = g.post(frame(10), batch_rows=3)  # 20 rows in 7 batches
        assert answer == IngestResponse(inserted=20, duplicates=0)
        assert g.post(frame(10)) == IngestResponse(inserted=0, duplicates=20)  # idempotent
        assert g.experiment(SPEC["name"]).n_units == 10

        units = g.units(SPEC["name"])
        first = next(u for u in units.units if u.unit == {"task": "t0"})
        assert first.n_replicates == 2
        assert math.isclose(first.measures["success_old"], 0.305)  # mean of 0.30 and 0.31
        assert first.covariates == {"hard": True, "family": "reach"}

        verdict = g.claim(
            {
                "name": "client-new-beats-old",
                "kind": "contrast",
                "experiment": SPEC["name"],
                "measures": ["success_new", "success_old"],
                "direction": "greater",
            }
        )
        assert isinstance(verdict, Verdict)
        # the paired differences are 0.10, 0.11, 0.12, 0.10, ...: their mean is 0.109
        assert verdict.verdict == "pass" and math.isclose(verdict.estimate or 0, 0.109)
        assert verdict.n_units == 10
        board = g.verdicts(SPEC["name"])
        assert [v.claim for v in board.verdicts] == ["client-new-beats-old"]
        assert board.summary.passed == 1


def test_rows_as_flat_dicts_and_wire_rows(server: LiveServer) -> None:
    with Gate(server.url) as g:
        g.register(SPEC)
        flat = frame(2, prefix="flat").to_dict("records")
        wire = ResultRow(
            unit={"task": "wire0"},
            replicate=0,
            measures={"success_new": 0.5, "success_old": 0.4, "episodes": 20},
            covariates={"hard": False, "family": "reach"},
        )
        assert g.post([*flat, wire, wire.model_dump()], SPEC["name"]) == IngestResponse(
            inserted=5, duplicates=1
        )


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda f: f.drop(columns=["episodes"]), "row 0: missing columns ['episodes']"),
        (lambda f: f.assign(extra=1), "row 0: columns ['extra'] are not in experiment"),
        (lambda f: f.assign(episodes=2.5), "row 0: episodes: a count must be a whole number"),
        (lambda f: f.assign(success_old=float("nan")), "row 0: success_old: expected a number"),
    ],
)
def test_a_bad_row_names_its_field_and_nothing_is_posted(
    server: LiveServer, change: object, message: str
) -> None:
    with Gate(server.url) as g:
        g.register(SPEC)
        before = g.experiment(SPEC["name"]).n_rows
        bad = change(frame(3, prefix="bad"))  # type: ignore[operator]
        with pytest.raises(RowError) as raised:
            g.post(bad)
        assert message in str(raised.value)
        assert g.experiment(SPEC["name"]).n_rows == before


def test_a_row_the_service_refuses_in_a_later_batch_stores_no_batch(server: LiveServer) -> None:
    """The service checks every batch (dry run) before the first is stored."""
    with Gate(server.url) as g:
        g.register(SPEC)
        before = g.experiment(SPEC["name"]).n_rows
        rows = frame(4, prefix="late")
        rows.loc[7, "success_new"] = 1.5  # a proportion over 1, in the fourth batch
        with pytest.raises(ServiceRefused) as raised:
            g.post(rows, batch_rows=2)
        assert raised.value.status == 422 and "checking batch 4 of 4" in str(raised.value)
        assert "a proportion must lie in [0, 1], got 1.5" in str(raised.value)
        assert g.experiment(SPEC["name"]).n_rows == before


def test_refusals_are_service_refused_with_the_detail(server: LiveServer) -> None:
    with Gate(server.url) as g:
        g.register(SPEC)
        with pytest.raises(ServiceRefused) as raised:
            g.register({**SPEC, "description": "another spec under the same name"})
        assert raised.value.status == 409
        with pytest.raises(ServiceRefused) as missing:
            g.post(frame(1), "client.nowhere.v1")
        assert missing.value.status == 404
        with pytest.raises(RowError, match="experiment: none given"):
            Gate(server.url).post(frame(1))


def gate(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gate_service.cli", *args],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=dict(os.environ),
        timeout=120,
    )


def test_cli_registers_a_spec_file_and_imports_a_csv_with_it(
    server: LiveServer, tmp_path: Path
) -> None:
    spec = tmp_path / "spec.yaml"
    spec.write_text(
        "name: client.cli.v1\nunit_keys: [task]\nreplicate_key: seed\n"
        "measures:\n  success_new: {type: proportion}\n  success_old: {type: proportion}\n"
    )
    rows = tmp_path / "rows.csv"
    rows.write_text("task,seed,success_new,success_old\nt1,0,0.5,0.4\nt1,1,0.6,0.4\nt2,0,0.7,0.5\n")

    done = gate("experiment", "register", str(spec), "--url", server.url)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("experiment client.cli.v1: registered, 0 rows")
    done = gate("import", str(rows), "--experiment-file", str(spec), "--url", server.url)
    assert done.returncode == 0, done.stderr
    assert "already registered (the same spec)" in done.stdout
    assert "3 rows to client.cli.v1: 3 inserted, 0 duplicates" in done.stdout
    units = httpx.get(f"{server.url}/experiments/client.cli.v1/units").json()
    assert units["n_units"] == 2 and units["n_rows"] == 3

    bad = tmp_path / "bad.yaml"
    bad.write_text("name: client.bad.v1\nunit_keys: [task]\n")
    done = gate("experiment", "register", str(bad), "--url", server.url)
    assert done.returncode == 2
    assert done.stderr.startswith("gate: error: ExperimentSpec: measures: Field required")
    assert httpx.get(f"{server.url}/experiments/client.bad.v1").status_code == 404


def test_the_example_script_runs_against_a_real_server(server: LiveServer) -> None:
    done = subprocess.run(
        [sys.executable, str(REPO / "examples" / "own_experiment.py"), "--url", server.url],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=dict(os.environ),
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert "inserted=36" in done.stdout or "duplicates=36" in done.stdout
    assert done.stdout.splitlines()[-1].startswith("pass - mean paired difference +0.")
