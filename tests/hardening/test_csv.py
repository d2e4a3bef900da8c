"""CSV export and import as an attacker and a careless user would use them (issue 10
items 1 and 4): formula neutralisation with a raw opt-out, export -> import -> export
giving the same bytes both ways, and a stream that fails midway ending in an error the
client sees, against a real server."""

from __future__ import annotations

import csv
import io
import json
import sqlite3
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from gate_service.api.csv_export import FORMULA_STARTS, neutralise
from gate_service.cli import main
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from tests.utils.server import LiveServer, start_server

SPEC = {
    "name": "tricky.v1",
    "description": "cells a spreadsheet would run",
    "unit_keys": ["name", "kind"],
    "replicate_key": "rep",
    "measures": {"x": {"type": "real"}, "p": {"type": "proportion"}, "n": {"type": "count"}},
    "covariates": {"c": "category", "d": "real", "b": "bool"},
}
#: Unit values that start with each character OWASP's rule names, a quote, or nothing.
NAMES = [
    "=1+1",
    "+cmd|' /C calc'!A0",
    "-2+3",
    "@SUM(A1:A9)",
    "\tTab",
    "\rCR",
    "'quoted",
    "''twice",
    "plain",
    'has "quotes", and, commas',
    "multi\nline",
    '=HYPERLINK("x")',
]
REPLICATES: list[int | str] = [0, -1, 7, "-x", "=rep", "'q", "seed a"]


def _rows() -> list[dict[str, object]]:
    rows: list[dict[str, object]] = []
    for i, name in enumerate(NAMES):
        for j, rep in enumerate(REPLICATES[: 2 + i % 6]):
            rows.append(
                {
                    "unit": {"name": name, "kind": ["-k", "k", "=k"][i % 3]},
                    "replicate": rep,
                    "measures": {
                        "x": [-0.5, -1e-05, 1e300, 5e-324, -0.0, 3.0][(i + j) % 6],
                        "p": [0.0, 1.0, 0.25][j % 3],
                        "n": 10 + j,
                    },
                    "covariates": {
                        "c": ["-neg", "=x", "", "@a", "arm"][i % 5],
                        "d": -3.25 * i,
                        "b": i % 2 == 0,
                    },
                    "producer": {
                        "name": "synthetic",
                        "version": ["=1.0", "0.1.0"][i % 2],
                        "run_id": ["-r", "+r", "r"][i % 3],
                    },
                }
            )
    return rows


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    folder = tmp_path_factory.mktemp("csv")
    url = f"sqlite:///{folder / 'gate.db'}"
    database = Database(url)
    upgrade(database.engine)
    database.dispose()
    with start_server(url, folder / "server.log") as live:
        yield live


def _register(server: LiveServer, name: str, rows: list[dict[str, object]] | None = None) -> None:
    httpx.post(f"{server.url}/experiments", json={**SPEC, "name": name}).raise_for_status()
    if rows:
        answer = httpx.post(f"{server.url}/experiments/{name}/results", json={"rows": rows})
        assert answer.status_code == 200, answer.text


def _export(server: LiveServer, name: str, **params: str) -> bytes:
    answer = httpx.get(
        f"{server.url}/experiments/{name}/results", params={"format": "csv", **params}
    )
    assert answer.status_code == 200, answer.text
    return answer.content


def test_the_rule() -> None:
    for start in FORMULA_STARTS:
        assert neutralise(f"{start}x") == f"'{start}x"
    assert neutralise("'x") == "''x"  # so that one leading quote can always be dropped
    assert neutralise("x=1") == "x=1" and neutralise("") == ""


@pytest.fixture(scope="module")
def tricky(server: LiveServer) -> str:
    _register(server, "tricky.v1", _rows())
    return "tricky.v1"


def test_no_text_cell_starts_a_formula_and_numbers_stay_numbers(
    server: LiveServer, tricky: str
) -> None:
    text = _export(server, tricky).decode()
    # lines end in CRLF (RFC 4180), so a cell holding a bare CR is quoted, not a line break
    assert text.startswith("name,kind,rep,x,p,n,c,d,b,producer_name,producer_version,run_id\r\n")
    assert '"\'\rCR"' in text
    records = list(csv.reader(io.StringIO(text, newline="")))
    header, body = records[0], records[1:]
    assert len(body) == len(_rows())
    text_columns = {"name", "kind", "c", "producer_version", "run_id"}
    for record in body:
        for column, value in zip(header, record, strict=True):
            if column in text_columns:
                assert not value.startswith(FORMULA_STARTS), (column, value)
    first = dict(zip(header, body[0], strict=True))
    assert first["name"] == "'=1+1" and first["kind"] == "'-k" and first["c"] == "'-neg"
    assert first["run_id"] == "'-r" and first["producer_version"] == "'=1.0"
    # numbers are the service's own: a negative stays a number a spreadsheet sums
    assert first["x"] == "-0.5" and first["rep"] == "0"
    by_name = {dict(zip(header, r, strict=True))["name"]: dict(zip(header, r, strict=True))
               for r in body}
    assert by_name["'" + NAMES[1]]["d"] == "-3.25"
    second = dict(zip(header, body[1], strict=True))
    assert second["rep"] == "-1" and second["x"] == "-1e-05"
    texts = {dict(zip(header, r, strict=True))["rep"] for r in body}
    assert {"'-x", "'=rep", "''q", "seed a"} <= texts  # text replicates, neutralised
    raw = list(csv.reader(io.StringIO(_export(server, tricky, raw="true").decode(), newline="")))
    assert raw[1][:2] == ["=1+1", "-k"] and [r[0] for r in raw[1:]][-1] == NAMES[-1]


@pytest.mark.parametrize("raw", [False, True], ids=["neutralised", "raw"])
def test_export_import_export_gives_the_same_bytes(
    server: LiveServer,
    tricky: str,
    tmp_path: Path,
    raw: bool,
    capsys: pytest.CaptureFixture[str],
) -> None:
    params = {"raw": "true"} if raw else {}
    exported = _export(server, tricky, **params)
    path = tmp_path / "rows.csv"
    path.write_bytes(exported)
    fresh = f"fresh-{'raw' if raw else 'default'}.v1"
    _register(server, fresh)
    status = main(
        [
            "import",
            str(path),
            "--experiment",
            fresh,
            "--url",
            server.url,
            "--batch-rows",
            "7",
            *(["--raw"] if raw else []),
        ]
    )
    out, err = capsys.readouterr()
    assert status == 0, err
    assert out.endswith(f"{len(_rows())} rows to {fresh}: {len(_rows())} inserted, 0 duplicates\n")
    assert _export(server, fresh, **params) == exported

    # and the rows themselves, types included (an integer replicate stays an integer)
    def rows_of(name: str) -> list[object]:
        page = httpx.get(f"{server.url}/experiments/{name}/results", params={"limit": 1000})
        return [json.dumps(r, sort_keys=True) for r in page.json()["rows"]]

    assert rows_of(fresh) == rows_of(tricky)


# -- a stream that fails -------------------------------------------------------------------


def _corrupt_last_row(server: LiveServer) -> int:
    """What a row stored before ingestion refused lone surrogates looks like: a unit key
    that is valid JSON text but not encodable as UTF-8 once parsed."""
    path = server.database_url.removeprefix("sqlite:///")
    with sqlite3.connect(path) as db:
        (row_id,) = db.execute("SELECT max(id) FROM results").fetchone()
        db.execute("UPDATE results SET unit_key = ? WHERE id = ?", ('["bad\\ud800", "k"]', row_id))
    return int(row_id)


def _plain_rows(n: int) -> list[dict[str, object]]:
    return [
        {
            "unit": {"name": f"unit-{i:05d}", "kind": "k"},
            "replicate": 0,
            "measures": {"x": 0.5, "p": 0.5, "n": 10},
            "covariates": {"c": "arm", "d": 1.0, "b": True},
            "producer": {"name": "synthetic", "version": "0.1.0", "run_id": "r1"},
        }
        for i in range(n)
    ]


def test_a_row_that_cannot_be_written_before_the_stream_starts_is_a_json_error(
    server: LiveServer,
) -> None:
    _register(server, "early.v1", _plain_rows(3))
    row_id = _corrupt_last_row(server)
    answer = httpx.get(f"{server.url}/experiments/early.v1/results", params={"format": "csv"})
    assert answer.status_code == 500  # not a 200 with an empty or partial body
    assert answer.json()["detail"] == (
        f"the CSV export of early.v1 failed: row id {row_id} of early.v1 cannot be written as "
        "UTF-8 text (surrogates not allowed: '\\ud800'); it was stored before ingestion "
        "refused such strings"
    )


def test_a_stream_that_fails_midway_ends_in_an_error_the_client_sees(
    server: LiveServer,
) -> None:
    _register(server, "midway.v1", _plain_rows(3_000))  # ~300 kB: several 64 KiB chunks
    row_id = _corrupt_last_row(server)
    received = bytearray()
    with httpx.stream(
        "GET", f"{server.url}/experiments/midway.v1/results", params={"format": "csv"}
    ) as answer:
        assert answer.status_code == 200  # the stream had started when the row was reached
        with pytest.raises(httpx.RemoteProtocolError, match="incomplete chunked read"):
            for chunk in answer.iter_bytes():
                received.extend(chunk)
    assert len(received) > 64 * 1024 and b"unit-02998" not in received
    assert httpx.get(f"{server.url}/healthz").status_code == 200  # the server carries on
    log = server.log.read_text()
    assert (
        f"CSV export of midway.v1 aborted midway: row id {row_id} of midway.v1 cannot be "
        "written as UTF-8 text"
    ) in log


def test_minus_zero_is_zero(server: LiveServer) -> None:
    """-0.0 and 0.0 are one value: a re-post with -0.0 is a duplicate, not a 409, and the
    export (so the round trip) writes one form."""
    row = _plain_rows(1)[0]
    minus = {**row, "measures": {"x": -0.0, "p": -0.0, "n": 10},
             "covariates": {"c": "arm", "d": -0.0, "b": True}}
    plus = {**row, "measures": {"x": 0.0, "p": 0.0, "n": 10},
            "covariates": {"c": "arm", "d": 0.0, "b": True}}
    _register(server, "zero.v1", [plus])
    again = httpx.post(f"{server.url}/experiments/zero.v1/results", json={"rows": [minus]})
    assert again.status_code == 200, again.text
    assert again.json() == {"inserted": 0, "duplicates": 1}
    _register(server, "zero2.v1", [minus])
    assert _export(server, "zero2.v1") == _export(server, "zero.v1")
