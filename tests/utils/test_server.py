"""The test helpers themselves: deadlines that fire, and a server that reports its own port."""

from __future__ import annotations

import time
from pathlib import Path

import httpx
import pytest

from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from tests.utils.server import LISTENING, WaitTimeout, start_server, wait_until


def test_wait_until_returns_the_first_truthy_value() -> None:
    calls = iter([0, None, "", 7, 8])
    assert wait_until(lambda: next(calls), 5, interval=0, message="a number") == 7


def test_wait_until_names_what_it_waited_for_when_the_deadline_passes() -> None:
    started = time.monotonic()
    with pytest.raises(WaitTimeout, match=r"timed out after 0.2 s waiting for the moon \(last: 0\)"):
        wait_until(lambda: 0, 0.2, interval=0.01, message="the moon")
    assert 0.2 <= time.monotonic() - started < 5


def test_wait_until_treats_ignored_errors_as_not_yet_and_reports_the_last() -> None:
    def refuse() -> bool:
        raise ConnectionError("refused")

    with pytest.raises(WaitTimeout, match="refused"):
        wait_until(refuse, 0.1, interval=0.01, message="a server", ignore=(ConnectionError,))
    with pytest.raises(ConnectionError):  # anything not ignored propagates at once
        wait_until(refuse, 10, message="a server")


def test_the_listening_line_pattern() -> None:
    found = LISTENING.match("gate: listening on http://127.0.0.1:43121")
    assert found and found.group(1) == "http://127.0.0.1:43121" and found.group(2) == "43121"
    assert LISTENING.match("gate: listening on http://[::1]:8000")
    assert not LISTENING.match("INFO: Uvicorn running on http://127.0.0.1:8000")


def test_two_servers_pick_their_own_ports_and_log_their_stderr(
    sqlite_url: str, tmp_path: Path
) -> None:
    database = Database(sqlite_url)
    upgrade(database.engine)
    database.dispose()
    with (
        start_server(sqlite_url, tmp_path / "a.log") as first,
        start_server(sqlite_url, tmp_path / "b.log") as second,
    ):
        assert first.url != second.url
        for server in (first, second):
            assert httpx.get(f"{server.url}/healthz").status_code == 200
    assert first.process.returncode is not None and second.process.returncode is not None
    assert f"gate: listening on {first.url}\n" in (tmp_path / "a.log").read_text()


def test_a_server_that_cannot_start_fails_with_its_log(tmp_path: Path) -> None:
    unmigrated = f"sqlite:///{tmp_path / 'other.db'}"
    older = Database(unmigrated)
    upgrade(older.engine, "0002")  # an older schema is refused (a new or empty file is migrated)
    older.dispose()
    with pytest.raises(AssertionError, match=r"(?s)without reporting its port.*gate db upgrade"):
        start_server(unmigrated, tmp_path / "server.log")
