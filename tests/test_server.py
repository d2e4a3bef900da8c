"""The in-process server of ``gate demo``: it holds its port from construction on."""

from __future__ import annotations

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
