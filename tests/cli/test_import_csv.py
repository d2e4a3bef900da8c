"""``gate import``: a CSV export loads into another service through the same validation."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path

import httpx
import pytest

from gate_service.cli import main
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from producers.client import GateClient
from producers.runner import run_producer
from producers.synthetic import EXPERIMENTS, PAIRWISE
from schemas import IngestResponse, ResultRow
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


# -- atomic or says what it did (issue 10 item 5) -------------------------------------------

SMALL = {
    "name": "small.v1", "description": "hand-made rows for the import checks",
    "unit_keys": ["source", "target"], "replicate_key": "seed",
    "measures": {"p": {"type": "proportion"}, "gain": {"type": "real"}, "n": {"type": "count"}},
    "covariates": {"label": "category"},
}
HEADER = "source,target,seed,p,gain,n,label,producer_name,producer_version,run_id"


def _lines(n: int) -> list[str]:
    return [f"s{i},t{i},0,0.5,-0.25,10,arm,synthetic,0.1.0,r1" for i in range(n)]


@pytest.fixture(scope="module")
def shared_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    """One server for the many small cases below; each registers its own experiment."""
    folder = tmp_path_factory.mktemp("import")
    url = f"sqlite:///{folder / 'gate.db'}"
    database = Database(url)
    upgrade(database.engine)
    database.dispose()
    with start_server(url, folder / "server.log") as server:
        yield server


def _experiment(server: LiveServer, name: str) -> str:
    spec = {**SMALL, "name": name}
    httpx.post(f"{server.url}/experiments", json=spec).raise_for_status()
    return name


def _n_rows(server: LiveServer, name: str) -> int:
    n: int = httpx.get(f"{server.url}/experiments/{name}/units").json()["n_rows"]
    return n


def _import(
    server: LiveServer, path: Path, name: str, *extra: str, capsys: pytest.CaptureFixture[str]
) -> tuple[int, str, list[str]]:
    status = main(["import", str(path), "--experiment", name, "--url", server.url, *extra])
    out, err = capsys.readouterr()
    return status, out, err.splitlines()


def test_a_bad_last_row_stores_nothing(
    shared_server: LiveServer, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """12 rows in batches of 5: the service's own check of batch 3 (a proportion of 1.5,
    which only the experiment's spec rules out) refuses the file before batch 1 is posted."""
    name = _experiment(shared_server, "last-row.v1")
    path = tmp_path / "rows.csv"
    bad = "s11,t11,0,1.5,0.0,10,arm,synthetic,0.1.0,r1"
    path.write_text("\n".join([HEADER, *_lines(11), bad]) + "\n")
    status, out, err = _import(shared_server, path, name, "--batch-rows", "5", capsys=capsys)
    assert status == 2 and out == ""
    assert len(err) == 1 and err[0].startswith(
        "gate: error: checking batch 3 of 3 (2 rows; nothing was stored): the service refused "
        "it (422)"
    ), err
    assert "rows.1.measures.p: a proportion must lie in [0, 1]" in err[0]
    assert _n_rows(shared_server, name) == 0
    # the same file, fixed, goes in whole
    path.write_text("\n".join([HEADER, *_lines(12)]) + "\n")
    status, out, err = _import(shared_server, path, name, "--batch-rows", "5", capsys=capsys)
    assert status == 0 and out == f"{path}: 12 rows to {name}: 12 inserted, 0 duplicates\n"
    assert _n_rows(shared_server, name) == 12


def test_a_conflict_with_stored_rows_in_a_later_batch_stores_nothing(
    shared_server: LiveServer, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    name = _experiment(shared_server, "stored-conflict.v1")
    first = tmp_path / "first.csv"
    first.write_text("\n".join([HEADER, "s11,t11,0,0.9,0.0,10,arm,synthetic,0.1.0,r1"]) + "\n")
    assert _import(shared_server, first, name, capsys=capsys)[0] == 0
    path = tmp_path / "rows.csv"
    path.write_text("\n".join([HEADER, *_lines(12)]) + "\n")  # s11/t11/0 with p 0.5, not 0.9
    status, _, err = _import(shared_server, path, name, "--batch-rows", "5", capsys=capsys)
    assert status == 2 and len(err) == 1 and "checking batch 3 of 3" in err[0] and "(409)" in err[0]
    assert _n_rows(shared_server, name) == 1


def test_a_key_repeated_with_other_values_in_the_file_stores_nothing(
    shared_server: LiveServer, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Two batches could not see each other at the service: the file is checked whole."""
    name = _experiment(shared_server, "in-file.v1")
    path = tmp_path / "rows.csv"
    again = "s0,t0,0,0.75,-0.25,10,arm,synthetic,0.1.0,r1"
    path.write_text("\n".join([HEADER, *_lines(6), again]) + "\n")
    status, _, err = _import(shared_server, path, name, "--batch-rows", "5", capsys=capsys)
    assert status == 2
    assert err == [f'gate: error: {path}: line 8: unit {{"source": "s0", "target": "t0"}} '
                   "replicate 0 repeats line 2 with other values"]
    other_label = "s0,t0,1,0.5,-0.25,10,bird,synthetic,0.1.0,r1"
    path.write_text("\n".join([HEADER, *_lines(6), other_label]) + "\n")
    status, _, err = _import(shared_server, path, name, capsys=capsys)
    assert status == 2 and err == [
        f'gate: error: {path}: line 8: unit {{"source": "s0", "target": "t0"}} has other '
        "covariates than on line 2"
    ]
    # the same row twice is a duplicate, not a clash
    twice = "s0,t0,0,0.5,-0.25,10,arm,synthetic,0.1.0,r1"
    path.write_text("\n".join([HEADER, *_lines(6), twice]) + "\n")
    status, out, _ = _import(shared_server, path, name, capsys=capsys)
    assert status == 0 and out.endswith(": 7 rows to in-file.v1: 6 inserted, 1 duplicates\n")


def test_a_byte_order_mark_is_accepted(
    shared_server: LiveServer, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    name = _experiment(shared_server, "bom.v1")
    path = tmp_path / "rows.csv"
    path.write_bytes(b"\xef\xbb\xbf" + ("\r\n".join([HEADER, *_lines(3)]) + "\r\n").encode())
    status, out, err = _import(shared_server, path, name, capsys=capsys)
    assert status == 0, err
    assert out == f"{path}: 3 rows to {name}: 3 inserted, 0 duplicates\n"


def test_unknown_columns_are_an_error_unless_ignored(
    shared_server: LiveServer, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    name = _experiment(shared_server, "columns.v1")
    path = tmp_path / "rows.csv"
    path.write_text("\n".join([HEADER + ",notes,gian", *(r + ",x,1" for r in _lines(2))]) + "\n")
    status, _, err = _import(shared_server, path, name, capsys=capsys)
    assert status == 2 and err == [
        f"gate: error: {path}: columns ['notes', 'gian'] are not in experiment {name}; "
        "pass --ignore-columns to skip them"
    ]
    assert _n_rows(shared_server, name) == 0
    status, out, _ = _import(shared_server, path, name, "--ignore-columns", capsys=capsys)
    assert status == 0 and "2 inserted" in out


MALFORMED = {
    "short-row": (
        ("\n".join([HEADER, *_lines(3), "s9,t9,0,0.5"]) + "\n").encode(),
        "{path}: line 5: 4 cells, the header (line 1) has 10",
    ),
    "long-row": (
        ("\n".join([HEADER, _lines(1)[0] + ",extra"]) + "\n").encode(),
        "{path}: line 2: 11 cells, the header (line 1) has 10",
    ),
    "unterminated-quote": (
        ("\n".join([HEADER, *_lines(2), 's9,"t9,0,0.5,0.0,10,arm,synthetic,0.1.0,r1']) + "\n")
        .encode(),
        "{path}: line 4: malformed CSV: unexpected end of data",
    ),
    "junk-after-quote": (
        ("\n".join([HEADER, 's9,"t9"x,0,0.5,0.0,10,arm,synthetic,0.1.0,r1']) + "\n").encode(),
        "{path}: line 2: malformed CSV: ',' expected after '\"'",
    ),
    "binary": (
        b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR",
        "{path}: binary data (a NUL byte at offset 8), not a CSV file",
    ),
    "latin-1": (
        ("\n".join([HEADER, "s\xe9,t0,0,0.5,0.0,10,arm,synthetic,0.1.0,r1"]) + "\n")
        .encode("latin-1"),
        f"{{path}}: not UTF-8 text (byte 0xe9 at offset {len(HEADER) + 2}); save the file as "
        "UTF-8",
    ),
    "utf-16": (
        ("\n".join([HEADER, *_lines(1)]) + "\n").encode("utf-16"),
        "{path}: binary data (a NUL byte at offset 3), not a CSV file",
    ),
    "empty": (b"", "{path}: empty file: expected a header line"),
    "repeated-column": (
        ("\n".join([HEADER + ",seed", _lines(1)[0] + ",0"]) + "\n").encode(),
        "{path}: columns repeat in the header: ['seed']",
    ),
}


@pytest.mark.parametrize("case", list(MALFORMED))
def test_a_malformed_file_is_one_line_exit_2_and_stores_nothing(
    shared_server: LiveServer, tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str
) -> None:
    name = _experiment(shared_server, f"malformed-{case}.v1")
    content, message = MALFORMED[case]
    path = tmp_path / "rows.csv"
    path.write_bytes(content)
    status, out, err = _import(shared_server, path, name, capsys=capsys)
    assert (status, out) == (2, "")
    assert err == ["gate: error: " + message.format(path=path)]
    assert _n_rows(shared_server, name) == 0


def test_a_failure_after_the_checks_says_what_was_stored(
    shared_server: LiveServer, tmp_path: Path, capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A post refused after every batch passed its check (a concurrent writer): the line
    says which batches went in, and a re-run completes the import."""
    name = _experiment(shared_server, "race.v1")
    path = tmp_path / "rows.csv"
    path.write_text("\n".join([HEADER, *_lines(12)]) + "\n")
    real = GateClient.post_results
    posted: list[int] = []

    def racing(self: GateClient, experiment: str, rows: Sequence[ResultRow]) -> IngestResponse:
        posted.append(len(rows))
        if len(posted) == 2:  # another writer stores one of batch 2's keys, other values
            clash = [rows[0].model_copy(update={"measures": {**rows[0].measures, "p": 0.0}})]
            real(self, experiment, clash)
        return real(self, experiment, rows)

    monkeypatch.setattr(GateClient, "post_results", racing)
    status, _, err = _import(shared_server, path, name, "--batch-rows", "5", capsys=capsys)
    assert status == 2 and len(err) == 1
    assert "posting 5 rows to race.v1: the service refused it (409)" in err[0]
    assert err[0].endswith(
        "; batches 1-1 of 3 were stored (5 inserted, 0 duplicates), nothing of batch 2, "
        "nothing after it; fix the rows it names, then run the import again (stored rows "
        "count as duplicates)"
    ), err[0]
    assert "{'" not in err[0]  # the conflict is a sentence, not a printed dict
    assert _n_rows(shared_server, name) == 6
