"""Issue 24's server defects: D6 (store faults), D7 (framing), D8 (token echo), D11 (500
bodies), D13 (Allow), against the in-process app on both databases or a real server."""

from __future__ import annotations

import http.client
import json
import sqlite3
from pathlib import Path
from urllib.parse import urlsplit

import pytest
from fastapi.testclient import TestClient

from gate_service.api.app import create_app
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.settings import Settings
from tests.utils.factories import NO_REPLICATE
from tests.utils.server import start_server

TOKEN = "gate_" + "A1b2C3d4E5" * 4 + "xyz"  # the shape of a token (43 characters after gate_)


@pytest.mark.parametrize("path", ["/login", "/", "/experiments", "/healthz", "/docs"])
def test_no_answer_can_be_framed(client: TestClient, path: str) -> None:
    answer = client.get(path, headers={"accept": "text/html"})
    assert answer.headers["x-frame-options"] == "DENY"
    assert answer.headers["content-security-policy"] == "frame-ancestors 'none'"


def test_a_token_is_never_echoed_in_an_error(client: TestClient) -> None:
    answer = client.get("/experiments", params={"token": TOKEN})
    assert answer.status_code == 422
    assert TOKEN not in answer.text and "gate_[redacted]" in answer.text
    answer = client.post("/tokens", json={"role": TOKEN})
    assert answer.status_code == 422
    assert TOKEN not in answer.text


@pytest.mark.parametrize(
    ("path", "methods"),
    [
        ("/claims", {"GET", "POST"}),
        ("/experiments", {"GET", "POST"}),
        ("/experiments/x/results", {"GET", "POST"}),
        ("/tokens", {"GET", "POST"}),
        ("/healthz", {"GET"}),
    ],
)
def test_options_and_405_name_every_method(
    client: TestClient, path: str, methods: set[str]
) -> None:
    answer = client.options(path)
    assert answer.status_code == 204, answer.text
    allowed = {m.strip() for m in answer.headers["allow"].split(",")}
    assert methods | {"OPTIONS"} <= allowed
    answer = client.patch(path, json={})
    assert answer.status_code == 405
    assert methods <= {m.strip() for m in answer.headers["allow"].split(",")}


def test_an_internal_error_is_json_and_keeps_the_connection(tmp_path: Path) -> None:
    """A corrupt stored spec (written behind the service's back) makes reading it fail:
    the 500 is JSON, names no internals, and the same connection serves the next request."""
    url = f"sqlite:///{tmp_path / 'gate.db'}"
    database = Database(url)
    upgrade(database.engine)
    database.dispose()
    with start_server(url, tmp_path / "server.log") as server:
        with server.client() as http_client:
            assert http_client.post("/experiments", json=NO_REPLICATE).status_code in (200, 201)
        with sqlite3.connect(tmp_path / "gate.db") as raw:
            raw.execute("UPDATE experiments SET spec = '{not json'")
        where = urlsplit(server.url)
        connection = http.client.HTTPConnection(where.hostname, where.port, timeout=30)
        connection.request("GET", f"/experiments/{NO_REPLICATE['name']}")
        broken = connection.getresponse()
        body = broken.read()
        assert broken.status == 500
        assert broken.getheader("content-type") == "application/json"
        assert "detail" in json.loads(body)
        assert b"Traceback" not in body
        connection.request("GET", "/healthz")  # the same socket: it was not closed
        again = connection.getresponse()
        assert again.status == 200 and json.loads(again.read())["status"] == "ok"
        connection.close()
        assert "internal error" in server.log.read_text()


def test_an_unreachable_postgresql_is_a_503_with_retry_after() -> None:
    url = "postgresql+psycopg://postgres@127.0.0.1:9/gate?connect_timeout=2"
    database = Database(url)
    app = create_app(Settings(database_url=url), database)
    with TestClient(app, raise_server_exceptions=False) as client:
        for method, path, body in (
            ("GET", "/experiments", None),
            ("POST", "/experiments", NO_REPLICATE),
        ):
            answer = client.request(method, path, json=body)
            assert answer.status_code == 503, answer.text
            assert answer.headers["retry-after"] == "10"
            assert "unreachable" in answer.json()["detail"]
        health = client.get("/healthz")
        assert health.status_code == 503
        assert "unreachable" in health.json()["detail"]
    database.dispose()


@pytest.mark.parametrize("path", ["/experiments", "/experiments/x/results"])
def test_a_trickled_body_is_cut_off(tmp_path: Path, path: str) -> None:
    """D10: a body that has not arrived whole GATE_BODY_TIMEOUT_S after the request began
    is a 408 and the connection is closed (one byte every 0.2 s kept it open before)."""
    import socket
    import time

    url = f"sqlite:///{tmp_path / 'gate.db'}"
    database = Database(url)
    upgrade(database.engine)
    database.dispose()
    with start_server(url, tmp_path / "server.log", GATE_BODY_TIMEOUT_S="1") as server:
        where = urlsplit(server.url)
        started = time.monotonic()
        with socket.create_connection((where.hostname, where.port), timeout=10) as sock:
            sock.sendall(
                f"POST {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                "Content-Length: 1000\r\n\r\n".encode()
            )
            answer = b""
            for _ in range(50):  # 10 s of trickling at most
                try:
                    sock.sendall(b" ")
                except OSError:
                    break
                sock.settimeout(0.2)
                try:
                    chunk = sock.recv(65536)
                except TimeoutError:
                    continue
                if not chunk:
                    break
                answer += chunk
                if b"\r\n\r\n" in answer:
                    break
            elapsed = time.monotonic() - started
            assert answer.startswith(b"HTTP/1.1 408"), answer
            assert b"connection: close" in answer.lower()
            sock.settimeout(5)
            rest = b""
            reset = False
            try:
                while chunk := sock.recv(65536):
                    rest += chunk
            except TimeoutError:
                pytest.fail("the connection stayed open after the 408")
            except ConnectionResetError:
                # The server closed with our trickled bytes unread, so the kernel sent a
                # reset instead of a FIN: the connection is closed, and what of the body
                # was still in flight is gone with it (seen once in CI).
                reset = True
        if not reset:
            assert b"GATE_BODY_TIMEOUT_S" in answer + rest
        assert elapsed < 5, elapsed
