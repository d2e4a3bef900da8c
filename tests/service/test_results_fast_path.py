"""`ResultsFastPath` answers a query-less ``POST /experiments/{name}/results`` byte for
byte as the FastAPI route does, for every outcome, and leaves every other request to it.

Two stores are set up alike; each step posts the same request to both, to one without a
query string (the fast path) and to the other with ``?dry_run=false`` (the route, which
means the same), and the answers must be equal: status, body bytes and headers. A spy on
the router records which requests reached FastAPI, so the comparison cannot pass by both
sides going the same way.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient

from gate_service.api.app import create_app
from gate_service.api.routes.results import post_results
from gate_service.db import results as results_store
from gate_service.db import tokens
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.settings import Settings
from tests.utils.factories import PAIRWISE, pair_rows, row
from tests.utils.server import start_server

EXP = PAIRWISE["name"]
RESULTS = f"/experiments/{EXP}/results"
#: what must be equal besides status and body
HEADERS = ("content-type", "content-length", "www-authenticate")
JSON = {"content-type": "application/json"}


class Side:
    """One store, its app, an in-process client, and the paths that reached the router."""

    def __init__(self, path: Path, *, max_body_bytes: int = 32 * 1024 * 1024) -> None:
        self.database = Database(f"sqlite:///{path}")
        upgrade(self.database.engine)
        settings = Settings(database_url=self.database.url, max_body_bytes=max_body_bytes)
        self.app: FastAPI = create_app(settings, self.database)
        self.routed: list[str] = []
        self.endpoints: list[Any] = []
        inner = self.app.router.middleware_stack

        async def spy(scope: Any, receive: Any, send: Any) -> None:
            self.routed.append(f"{scope['method']} {scope['path']}")
            await inner(scope, receive, send)
            self.endpoints.append(scope.get("endpoint"))  # what routing chose

        self.app.router.middleware_stack = spy
        self.client = TestClient(self.app, raise_server_exceptions=False)
        assert self.client.post("/experiments", json=PAIRWISE).status_code == 201
        self.routed.clear()
        self.endpoints.clear()

    def token(self, role: str) -> str:
        with self.database.session() as session:
            return tokens.create(session, role, f"test-{role}")

    def stored(self) -> Any:
        return self.client.get(RESULTS, params={"limit": 10000}).json()


@pytest.fixture
def sides(tmp_path: Path) -> Iterator[tuple[Side, Side]]:
    fast, routed = Side(tmp_path / "fast.db"), Side(tmp_path / "routed.db")
    yield fast, routed
    for side in (fast, routed):
        side.client.close()
        side.database.dispose()


def _answer(response: httpx.Response) -> tuple[int, bytes, dict[str, str | None]]:
    return (
        response.status_code,
        response.content,
        {name: response.headers.get(name) for name in HEADERS},
    )


def _both(
    fast: Side,
    routed: Side,
    path: str = RESULTS,
    *,
    headers: tuple[dict[str, str], dict[str, str]] | None = None,
    **request: Any,
) -> tuple[int, bytes, dict[str, str | None]]:
    """Post to both sides; assert the answers equal and that only the routed one reached
    FastAPI's router; return the answer."""
    before = (len(fast.routed), len(routed.routed))
    fast_headers, routed_headers = headers or ({}, {})
    a = fast.client.post(path, headers=fast_headers, **request)
    b = routed.client.post(f"{path}?dry_run=false", headers=routed_headers, **request)
    assert fast.routed[before[0] :] == [], "the fast path handed the request to FastAPI"
    assert routed.routed[before[1] :] == [f"POST {path}"]
    assert _answer(a) == _answer(b)
    return _answer(a)


def test_every_outcome_of_a_batch_is_answered_as_the_route_answers_it(
    sides: tuple[Side, Side],
) -> None:
    fast, routed = sides
    rows = pair_rows(4, seeds=2)
    assert _both(fast, routed, json={"rows": rows})[:2] == (200, b'{"inserted":8,"duplicates":0}')
    assert _both(fast, routed, json={"rows": rows})[1] == b'{"inserted":0,"duplicates":8}'
    clash = [{**rows[0], "measures": {**rows[0]["measures"], "n_eval": 7}}]
    assert _both(fast, routed, json={"rows": clash})[0] == 409
    bad = [{**rows[0], "measures": {**rows[0]["measures"], "success_transfer": 1.5}}]
    assert _both(fast, routed, json={"rows": bad})[0] == 422
    assert _both(fast, routed, "/experiments/nope/results", json={"rows": rows})[0] == 404
    too_many = {"rows": [row(source=f"s{i}") for i in range(10_001)]}
    assert _both(fast, routed, json=too_many)[0] == 413
    for content in (b"", b"not json", b"[1, 2]", json.dumps({"rows": []}).encode()):
        status = _both(fast, routed, content=content, headers=_json_headers())[0]
        assert status == 422, content
    deep = b'{"rows": ' + b"[" * 1000 + b"]" * 1000 + b"}"
    assert _both(fast, routed, content=deep, headers=_json_headers())[0] == 422
    surrogate = json.dumps({"rows": [row(source="\ud800")]}).encode()
    assert _both(fast, routed, content=surrogate, headers=_json_headers())[0] == 422
    assert fast.stored() == routed.stored()
    assert len(fast.stored()["rows"]) == 8


def _json_headers() -> tuple[dict[str, str], dict[str, str]]:
    return JSON, JSON


def test_tokens_are_checked_as_the_route_checks_them(sides: tuple[Side, Side]) -> None:
    fast, routed = sides
    batch = {"rows": [row()]}
    tokens_of = {role: (fast.token(role), routed.token(role)) for role in ("read", "producer")}

    def bearer(role: str) -> tuple[dict[str, str], dict[str, str]]:
        a, b = tokens_of[role]
        return {"authorization": f"Bearer {a}"}, {"authorization": f"Bearer {b}"}

    no_token = _both(fast, routed, json=batch)
    assert no_token[0] == 401 and no_token[2]["www-authenticate"] == "Bearer"
    assert _both(fast, routed, json=batch, headers=bearer("read"))[0] == 403
    wrong = {"authorization": "Bearer gate_wrong"}
    assert _both(fast, routed, json=batch, headers=(wrong, wrong))[0] == 401
    basic = {"authorization": "Basic dXNlcjpwYXNz"}
    assert _both(fast, routed, json=batch, headers=(basic, basic))[0] == 401
    assert _both(fast, routed, json=batch, headers=bearer("producer"))[0] == 200
    assert fast.stored() == routed.stored()


def test_an_unexpected_error_is_the_route_s_500(
    sides: tuple[Side, Side], monkeypatch: pytest.MonkeyPatch
) -> None:
    fast, routed = sides

    def broken(*_args: Any, **_kwargs: Any) -> Any:
        raise RuntimeError("the store broke")

    monkeypatch.setattr(results_store, "ingest", broken)
    answer = _both(fast, routed, json={"rows": [row()]})
    assert answer[0] == 500


def test_a_body_over_the_limit_is_the_route_s_413(tmp_path: Path) -> None:
    fast = Side(tmp_path / "fast.db", max_body_bytes=1000)
    routed = Side(tmp_path / "routed.db", max_body_bytes=1000)
    body = json.dumps({"rows": pair_rows(10, seeds=1)}).encode()
    assert len(body) > 1000

    def chunked() -> Iterator[bytes]:  # no content-length: the limit trips while reading
        yield from (body[i : i + 300] for i in range(0, len(body), 300))

    a, b = (
        _answer(side.client.post(path, content=chunked(), headers=JSON))
        for side, path in ((fast, RESULTS), (routed, f"{RESULTS}?dry_run=false"))
    )
    assert a == b and a[0] == 413
    assert fast.routed == [] and routed.routed == [f"POST {RESULTS}"]


def test_other_requests_go_to_fastapi(sides: tuple[Side, Side]) -> None:
    fast, _ = sides
    batch = {"rows": [row()]}
    fast.client.post(f"{RESULTS}?dry_run=true", json=batch)
    fast.client.post(f"{RESULTS}/", json=batch)
    fast.client.get(RESULTS)
    fast.client.post(f"/experiments/{EXP}/resultsx", json=batch)
    assert fast.routed == [
        f"POST {RESULTS}",
        f"POST {RESULTS}/",
        f"GET {RESULTS}",
        f"POST /experiments/{EXP}/resultsx",
    ]


def test_fastapi_routes_these_requests_to_post_results(sides: tuple[Side, Side]) -> None:
    """The route the fast path stands in for is the one FastAPI chooses for its requests
    (no route listed before it takes them): the router's choice, seen after routing."""
    _, routed = sides
    routed.client.post(f"{RESULTS}?dry_run=false", json={"rows": [row()]})
    assert routed.endpoints == [post_results]


def test_over_real_http_the_answers_are_the_route_s(tmp_path: Path) -> None:
    """Through a real ``gate serve`` (uvicorn on loopback): a batch, its re-post, a clash
    and an unknown experiment, each to the fast path and to the route."""
    database = Database(f"sqlite:///{tmp_path / 'live.db'}")
    upgrade(database.engine)
    with start_server(database.url, tmp_path / "server.log") as server, server.client() as http:
        assert http.post("/experiments", json=PAIRWISE).status_code == 201
        rows = pair_rows(3, seeds=1)
        first = http.post(RESULTS, json={"rows": rows})
        assert _answer(first)[:2] == (200, b'{"inserted":3,"duplicates":0}')
        clash = [{**rows[0], "measures": {**rows[0]["measures"], "n_eval": 7}}]
        for body in ({"rows": rows}, {"rows": clash}):
            a = http.post(RESULTS, json=body)
            b = http.post(f"{RESULTS}?dry_run=false", json=body)
            assert _answer(a) == _answer(b)
        a = http.post("/experiments/nope/results", json={"rows": rows})
        b = http.post("/experiments/nope/results?dry_run=false", json={"rows": rows})
        assert _answer(a) == _answer(b) and a.status_code == 404
    database.dispose()
