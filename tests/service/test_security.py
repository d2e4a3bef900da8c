"""Open mode is not a CSRF hole: content types, the Host check, cross-origin writes.

Against a real ``gate serve`` on loopback, as a browser page (another origin, or a
rebound DNS name) would reach it, and as the dashboard's own forms do.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from urllib.parse import urlsplit

import httpx
import pytest
from fastapi.testclient import TestClient

from gate_service.api.app import create_app
from gate_service.api.security import split_host
from gate_service.db import tokens
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.settings import Settings
from tests.utils.factories import PAIRWISE, row
from tests.utils.server import LiveServer, start_server

EXP = PAIRWISE["name"]
RESULTS = f"/experiments/{EXP}/results"
BATCH = json.dumps({"rows": [row()]}).encode()


@pytest.fixture
def server(sqlite_url: str, tmp_path: Path) -> Iterator[LiveServer]:
    """An open-mode server (no token) on a fresh SQLite file."""
    database = Database(sqlite_url)
    upgrade(database.engine)
    database.dispose()
    with start_server(sqlite_url, tmp_path / "server.log") as live:
        yield live


def _stored_rows(http: httpx.Client) -> int:
    return len(http.get(RESULTS).json()["rows"])


# (content-type header or None for none at all) that a page can send without a preflight
SIMPLE_TYPES = [
    "text/plain",
    "text/plain;charset=UTF-8",
    "application/x-www-form-urlencoded",
    "multipart/form-data; boundary=x",
    None,
]


@pytest.mark.parametrize("content_type", SIMPLE_TYPES)
def test_every_json_route_refuses_other_content_types_with_415(
    server: LiveServer, content_type: str | None
) -> None:
    headers = {} if content_type is None else {"content-type": content_type}
    with server.client() as http:
        spec = json.dumps(PAIRWISE).encode()
        answer = http.post("/experiments", content=spec, headers=headers)
        assert answer.status_code == 415, answer.text
        assert "application/json" in answer.json()["detail"]
        assert http.get("/experiments").json() == []

        assert http.post("/experiments", json=PAIRWISE).status_code == 201
        # the results route parses raw bytes itself: it took text/plain before
        answer = http.post(RESULTS, content=BATCH, headers=headers)
        assert answer.status_code == 415, answer.text
        assert _stored_rows(http) == 0

        entity = json.dumps({"attributes": {"class": "arm"}}).encode()
        answer = http.put("/entities/morphology/ur5e", content=entity, headers=headers)
        assert answer.status_code == 415
        assert http.get("/entities/morphology").json() == []

        claim = json.dumps({"name": "c", "kind": "association", "experiment": EXP}).encode()
        assert http.post("/claims", content=claim, headers=headers).status_code == 415
        assert http.get("/claims").json() == []

        token_request = json.dumps({"role": "admin"}).encode()
        assert http.post("/tokens", content=token_request, headers=headers).status_code == 415

        # and the same body as application/json goes through
        assert http.post(
            RESULTS, content=BATCH, headers={"content-type": "application/json"}
        ).json() == {
            "inserted": 1,
            "duplicates": 0,
        }


def test_open_mode_refuses_a_host_that_is_not_the_bound_address(
    server: LiveServer, sqlite_url: str
) -> None:
    port = urlsplit(server.url).port
    with server.client() as http:
        http.post("/experiments", json=PAIRWISE).raise_for_status()
        # DNS rebinding: evil.example now resolves to 127.0.0.1; the browser still says so
        for host in (f"evil.example:{port}", "evil.example", f"127.0.0.1.evil.example:{port}"):
            read = http.get(RESULTS, headers={"host": host})
            assert read.status_code == 400, (host, read.text)
            assert "Host" in read.json()["detail"]
            write = http.post(RESULTS, json={"rows": [row()]}, headers={"host": host})
            assert write.status_code == 400
        assert _stored_rows(http) == 0
        for host in (f"127.0.0.1:{port}", f"localhost:{port}", "localhost", "LOCALHOST"):
            assert http.get(RESULTS, headers={"host": host}).status_code == 200, host
        assert http.get("/healthz", headers={"host": "evil.example"}).status_code == 400

        # with a token the service is not open: a name in front of it (a proxy) is fine
        database = Database(sqlite_url)
        with database.session() as session:
            admin = tokens.create(session, "admin", "proxy")
        database.dispose()
        behind_proxy = http.get(
            RESULTS, headers={"host": "gate.example", "authorization": f"Bearer {admin}"}
        )
        assert behind_proxy.status_code == 200


def test_allowed_hosts_extends_the_names_open_mode_serves(sqlite_url: str, tmp_path: Path) -> None:
    with (
        start_server(
            sqlite_url, tmp_path / "server.log", GATE_ALLOWED_HOSTS="gate.internal, other.internal"
        ) as live,
        live.client() as http,
    ):
        assert http.get("/experiments", headers={"host": "gate.internal:8000"}).status_code == 200
        assert http.get("/experiments", headers={"host": "other.internal"}).status_code == 200
        assert http.get("/experiments", headers={"host": "evil.example"}).status_code == 400


def test_cross_origin_writes_are_refused(server: LiveServer) -> None:
    own = server.url
    port = urlsplit(own).port or 0
    with server.client() as http:
        for headers in (
            {"origin": "http://evil.example"},
            {"origin": "null"},
            {"origin": own.replace("127.0.0.1", "localhost")},  # same site, other origin
            {"origin": f"http://127.0.0.1:{port + 1}"},  # another port
            {"sec-fetch-site": "cross-site"},
            {"sec-fetch-site": "same-site"},
            {"origin": own, "sec-fetch-site": "cross-site"},
        ):
            answer = http.post("/experiments", json=PAIRWISE, headers=headers)
            assert answer.status_code == 403, (headers, answer.text)
            assert "cross-origin" in answer.json()["detail"]
            assert http.post(RESULTS, json={"rows": [row()]}, headers=headers).status_code == 403
        assert http.get("/experiments").json() == []

        # the service's own pages, a typed URL and command-line clients (no Origin) write
        assert (
            http.post(
                "/experiments",
                json=PAIRWISE,
                headers={"origin": own, "sec-fetch-site": "same-origin"},
            ).status_code
            == 201
        )
        assert (
            http.post(RESULTS, json={"rows": [row()]}, headers={"sec-fetch-site": "none"}).json()[
                "inserted"
            ]
            == 1
        )
        assert http.post(RESULTS, json={"rows": [row(seed=1)]}).json()["inserted"] == 1

        # reads from another origin are answered, but no CORS header lets its page see them
        read = http.get("/experiments", headers={"origin": "http://evil.example"})
        assert read.status_code == 200
        assert "access-control-allow-origin" not in read.headers
        preflight = http.options(
            RESULTS,
            headers={
                "origin": "http://evil.example",
                "access-control-request-method": "POST",
                "access-control-request-headers": "content-type",
            },
        )
        assert "access-control-allow-origin" not in preflight.headers


def test_allowed_origins_may_write_and_get_cors_headers(sqlite_url: str, tmp_path: Path) -> None:
    dash = "https://dash.example"
    with (
        start_server(sqlite_url, tmp_path / "server.log", GATE_ALLOWED_ORIGINS=dash) as live,
        live.client() as http,
    ):
        preflight = http.options(
            "/experiments",
            headers={"origin": dash, "access-control-request-method": "POST"},
        )
        assert preflight.headers.get("access-control-allow-origin") == dash
        assert http.post("/experiments", json=PAIRWISE, headers={"origin": dash}).status_code == 201
        evil = http.post(RESULTS, json={"rows": [row()]}, headers={"origin": "http://evil.example"})
        assert evil.status_code == 403


def test_the_dashboard_sign_in_form_still_works(server: LiveServer, sqlite_url: str) -> None:
    database = Database(sqlite_url)
    with database.session() as session:
        read = tokens.create(session, "read", "browser")
    database.dispose()
    own = server.url
    form = {"content-type": "application/x-www-form-urlencoded"}
    browser = {"origin": own, "sec-fetch-site": "same-origin", **form}
    with httpx.Client(base_url=own, timeout=30) as http:
        signed_in = http.post("/login", content=f"token={read}&next=/", headers=browser)
        assert signed_in.status_code == 303, signed_in.text
        assert "gate_token" in signed_in.headers["set-cookie"]
        assert http.get("/", headers={"accept": "text/html"}).status_code == 200
        assert http.get(
            RESULTS.replace(EXP, "x"), headers={"accept": "application/json"}
        ).status_code in (
            401,
            404,
        )
        assert (
            http.post(
                "/logout", headers={"origin": own, "sec-fetch-site": "same-origin"}
            ).status_code
            == 303
        )
    with httpx.Client(base_url=own, timeout=30) as http:
        # another site's page cannot sign its visitor in with the attacker's token
        forged = http.post(
            "/login",
            content=f"token={read}&next=/",
            headers={"origin": "http://evil.example", **form},
        )
        assert forged.status_code == 403
        assert "gate_token" not in forged.headers.get("set-cookie", "")


def test_the_last_token_revoked_does_not_open_a_non_loopback_service(database: Database) -> None:
    settings = Settings(database_url=database.url, bind_host="0.0.0.0")
    with TestClient(create_app(settings, database)) as http:
        answer = http.get("/experiments")
        assert answer.status_code == 401
        assert "not on loopback" in answer.json()["detail"]
        with database.session() as session:
            admin = tokens.create(session, "admin", "ops")
        assert (
            http.get("/experiments", headers={"authorization": f"Bearer {admin}"}).status_code
            == 200
        )
    # on loopback, revoking the last token keeps the store closed (issue 24, D14) until
    # an admin releases it (`gate token open-mode --confirm`): then it is open
    loopback = Settings(database_url=database.url, bind_host="127.0.0.1")
    with database.session() as session:
        for info in tokens.list_tokens(session):
            tokens.revoke(session, info.id)
    with TestClient(create_app(loopback, database)) as http:
        assert http.get("/experiments", headers={"host": "127.0.0.1"}).status_code == 401
        with database.session() as session:
            tokens.release_open_mode(session)
        assert http.get("/experiments", headers={"host": "127.0.0.1"}).status_code == 200


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        ("127.0.0.1:8000", ("127.0.0.1", 8000)),
        ("LocalHost", ("localhost", None)),
        ("[::1]:8000", ("::1", 8000)),
        ("[::1]", ("::1", None)),
        ("evil.example:x", ("evil.example", None)),
    ],
)
def test_split_host(value: str, expected: tuple[str, int | None]) -> None:
    assert split_host(value) == expected
