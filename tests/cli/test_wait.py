"""``gate wait URL --timeout S``: the CI job's bounded wait for a healthy service."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

from tests.utils.paths import REPO
from tests.utils.server import LiveServer


@pytest.fixture
def db_url(sqlite_url: str) -> str:
    return sqlite_url


def gate_wait(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "wait", *args],
        capture_output=True, text=True, cwd=REPO, env=env or dict(os.environ), timeout=120,
    )


def test_a_dead_service_fails_after_the_timeout_with_one_line() -> None:
    started = time.monotonic()
    done = gate_wait("http://127.0.0.1:9", "--timeout", "2", "--interval", "0.2")
    elapsed = time.monotonic() - started
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.splitlines() == [
        "gate: error: http://127.0.0.1:9: not healthy after 2 s (last: cannot reach "
        "http://127.0.0.1:9 (ConnectError: [Errno 111] Connection refused))"
    ]
    assert 2.0 <= elapsed < 30.0  # waited the whole deadline, not forever


@pytest.fixture
def not_the_gate() -> Iterator[str]:
    """An HTTP server that answers 404 to everything (something else on the port)."""

    class NotFound(BaseHTTPRequestHandler):
        def do_GET(self) -> None:  # noqa: N802 - the stdlib's name
            self.send_response(404)
            self.send_header("content-type", "text/plain")
            self.end_headers()
            self.wfile.write(b"nothing here")

        def log_message(self, *_args: object) -> None:
            pass

    server = ThreadingHTTPServer(("127.0.0.1", 0), NotFound)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    thread.join(timeout=10)


def test_a_service_that_is_not_healthy_says_what_it_answered(not_the_gate: str) -> None:
    done = gate_wait(not_the_gate, "--timeout", "1", "--interval", "0.2")
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        f"gate: error: {not_the_gate}: not healthy after 1 s (last: the service refused it "
        "(404): nothing here)"
    ]


def test_a_live_service_is_healthy_at_once(live_server: LiveServer) -> None:
    done = gate_wait(live_server.url, "--timeout", "30")
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f"gate: {live_server.url} is healthy after ")
    assert done.stdout.rstrip().endswith("(gate 0.1.0, sqlite database)")
    assert done.stdout.count("\n") == 1


def test_the_url_comes_from_gate_url(live_server: LiveServer) -> None:
    done = gate_wait("--timeout", "30", env={**os.environ, "GATE_URL": live_server.url})
    assert done.returncode == 0, done.stderr


def test_no_url_and_bad_timeouts_are_one_line() -> None:
    env = {k: v for k, v in os.environ.items() if k != "GATE_URL"}
    done = gate_wait(env=env)
    assert done.returncode == 2
    assert done.stderr.splitlines() == ["gate: error: no service URL: pass URL or set GATE_URL"]
    done = gate_wait("http://127.0.0.1:9", "--timeout", "0")
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        "gate: error: --timeout and --interval must be positive numbers of seconds"
    ]
