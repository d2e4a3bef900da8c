"""The in-process server of ``gate demo``: it holds its port from construction on."""

from __future__ import annotations

import os
import socket
from pathlib import Path

import httpx
import pytest

from gate_service.server import BackgroundServer, listening_socket, prepare_database, socket_url
from gate_service.settings import Settings


def test_background_server_binds_port_0_and_reports_the_real_port(tmp_path: Path) -> None:
    settings = Settings(database_url=f"sqlite:///{tmp_path / 'gate.db'}")
    database = prepare_database(settings, migrate=True)
    try:
        server = BackgroundServer(settings, database)
        assert server.port > 0 and server.url == f"http://127.0.0.1:{server.port}"
        with pytest.raises(OSError):  # already held: nobody else can take it in between
            listening_socket("127.0.0.1", server.port)
        with server:
            assert httpx.get(f"{server.url}/healthz", timeout=10).status_code == 200
        with pytest.raises(httpx.TransportError):
            httpx.get(f"{server.url}/healthz", timeout=2)
    finally:
        database.dispose()


def test_listening_socket_and_its_url() -> None:
    with listening_socket("127.0.0.1", 0) as sock:
        port = sock.getsockname()[1]
        assert port > 0 and socket_url(sock) == f"http://127.0.0.1:{port}"
        with socket.create_connection(("127.0.0.1", port), timeout=5):
            pass  # it listens before anything serves


def test_an_ipv6_url_puts_the_host_in_brackets() -> None:
    try:
        sock = listening_socket("::1", 0)
    except OSError:
        pytest.skip("no IPv6 loopback here")
    with sock:
        assert socket_url(sock) == f"http://[::1]:{sock.getsockname()[1]}"


def test_gate_serve_tunes_the_collector_before_serving(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``gate serve`` (one process) runs uvicorn with `SERVER_GC_THRESHOLDS` set; the
    process's own thresholds are put back afterwards."""
    import gc

    import uvicorn

    from gate_service.cli import main
    from gate_service.server import SERVER_GC_THRESHOLDS

    seen: list[tuple[int, int, int]] = []
    def run(_self: uvicorn.Server, sockets: object = None) -> None:
        seen.append(gc.get_threshold())

    monkeypatch.setattr(uvicorn.Server, "run", run)
    monkeypatch.setenv("GATE_DATABASE_URL", f"sqlite:///{tmp_path / 'gate.db'}")
    before = gc.get_threshold()
    try:
        assert main(["serve", "--port", "0", "--log-level", "warning"]) == 0
    finally:
        gc.set_threshold(*before)
    assert seen == [SERVER_GC_THRESHOLDS]
    assert SERVER_GC_THRESHOLDS != before  # CPython's default is 700, 10, 10


def test_each_worker_process_tunes_the_collector(tmp_path: Path) -> None:
    """``--workers N``: every worker builds its app through `worker_app`, which tunes the
    collector of its process as the single-process server does."""
    import subprocess
    import sys

    code = (
        "import gc; from gate_service.cli.serve import worker_app; "
        "app = worker_app(); print(type(app).__name__, gc.get_threshold())"
    )
    env = {**os.environ, "GATE_DATABASE_URL": f"sqlite:///{tmp_path / 'gate.db'}"}
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["FastAPI", "(10000,", "50,", "100)"]
