"""The outermost middleware: what every answer shares, whatever raised inside.

- Every response carries ``X-Frame-Options: DENY`` and ``Content-Security-Policy:
  frame-ancestors 'none'``: no page of the service (the login and logout forms among
  them) can be framed by another site.
- A fault of the store (SQLite: the disk is full, a disk I/O error, the file cannot be
  opened or stays locked; PostgreSQL: the connection is refused or lost, e.g. during a
  restart) is a JSON 503 ``{"detail": ...}`` with ``Retry-After``, and the fault is noted
  for ``/healthz`` (`StoreFaults`).
- Any other exception a route lets out is a JSON 500 ``{"detail": ...}`` (its traceback
  goes to the log, not to the client), sent as a whole response, so the kept-alive
  connection stays usable; only a response that had already started (a CSV stream that
  fails midway) is aborted by re-raising, so its client never reads a clean truncation.
- ``OPTIONS`` on a route's path answers 204 with ``Allow`` naming every method served
  there, and a 405 names them all too (Starlette named only the first route's).
"""

from __future__ import annotations

import json
import logging
import sqlite3
import threading
import time
from dataclasses import dataclass
from typing import Any

from sqlalchemy.exc import DBAPIError
from starlette.routing import Match

log = logging.getLogger(__name__)

Scope = dict[str, Any]

#: Seconds a client is told to wait after a store fault.
STORE_RETRY_AFTER_S = 10
#: How long a fault a request met keeps /healthz reporting it (a write that succeeds
#: since ends it sooner).
FAULT_MEMORY_S = 60.0
FRAME_HEADERS = [
    (b"x-frame-options", b"DENY"),
    (b"content-security-policy", b"frame-ancestors 'none'"),
]
_FRAME_NAMES = frozenset(name for name, _ in FRAME_HEADERS)
#: SQLite messages that mean the store cannot serve (not a bug of the request).
_SQLITE_FAULTS = (
    "database or disk is full",
    "disk i/o error",
    "unable to open database file",
    "database is locked",
    "attempt to write a readonly database",
)


def store_fault(exc: BaseException) -> str | None:
    """What is wrong with the store, if ``exc`` (or what caused it) is a store fault
    rather than a bug: a SQLite error of `_SQLITE_FAULTS`, a psycopg OperationalError or
    InterfaceError (a refused or lost connection), or a connection SQLAlchemy invalidated."""
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        seen.add(id(current))
        orig = getattr(current, "orig", None) or current
        module, name = type(orig).__module__, type(orig).__name__
        if module.startswith("sqlite3") or isinstance(orig, sqlite3.Error):
            text = str(orig).lower()
            for fault in _SQLITE_FAULTS:
                if fault in text:
                    return f"the SQLite store failed: {fault}"
        elif (module.startswith("psycopg") and name in ("OperationalError", "InterfaceError")) or (
            isinstance(current, DBAPIError) and current.connection_invalidated
        ):
            lines = str(orig).strip().splitlines()
            return "the database is unreachable: " + (lines[0] if lines else name)
        current = current.__cause__ or current.__context__
    return None


@dataclass
class StoreFaults:
    """The last store fault a request met, for ``/healthz`` (thread-safe)."""

    message: str | None = None
    at: float = 0.0

    def __post_init__(self) -> None:
        self._lock = threading.Lock()

    def note(self, message: str) -> None:
        with self._lock:
            self.message, self.at = message, time.monotonic()

    def recent(self) -> str | None:
        with self._lock:
            if self.message is not None and time.monotonic() - self.at <= FAULT_MEMORY_S:
                return self.message
            return None

    def clear(self) -> None:
        with self._lock:
            self.message = None


def _json_start(status: int, body: bytes, extra: list[tuple[bytes, bytes]]) -> dict[str, Any]:
    return {
        "type": "http.response.start",
        "status": status,
        "headers": [
            (b"content-type", b"application/json"),
            (b"content-length", str(len(body)).encode()),
            *FRAME_HEADERS,
            *extra,
        ],
    }


_WRITES = frozenset({"POST", "PUT", "PATCH", "DELETE"})
#: The methods a route of the service may serve (OPTIONS is answered here).
_METHODS = ("GET", "HEAD", "POST", "PUT", "PATCH", "DELETE")


def allowed_methods(app: Any, scope: Scope) -> list[str]:
    """Every method some route of ``app`` fully matches at ``scope``'s path (OPTIONS
    added), asked of the router's own matching (routers included in routers too)."""
    methods: set[str] = set()
    for method in _METHODS:
        probe = {**scope, "type": "http", "method": method}
        if any(route.matches(probe)[0] == Match.FULL for route in app.router.routes):
            methods.add(method)
    if methods:
        methods.add("OPTIONS")
    return sorted(methods)


class HardeningMiddleware:
    def __init__(self, app: Any, fastapi_app: Any, faults: StoreFaults) -> None:
        self.app = app
        self.fastapi_app = fastapi_app
        self.faults = faults

    async def __call__(self, scope: Scope, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = dict(scope.get("headers") or [])
        if (
            scope["method"] == "OPTIONS"
            and b"access-control-request-method" not in headers  # a CORS preflight
            and (methods := allowed_methods(self.fastapi_app, scope))
        ):
            await send(
                {
                    "type": "http.response.start",
                    "status": 204,
                    "headers": [(b"allow", ", ".join(methods).encode()), *FRAME_HEADERS],
                }
            )
            await send({"type": "http.response.body", "body": b""})
            return
        started = False

        async def guarded_send(message: dict[str, Any]) -> None:
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
                out = [
                    (k, v) for k, v in message.get("headers", []) if k.lower() not in _FRAME_NAMES
                ]
                out.extend(FRAME_HEADERS)
                if (
                    self.faults.message is not None
                    and message["status"] < 400
                    and scope["method"] in _WRITES
                ):
                    self.faults.clear()  # a write went through: the store serves again
                if message["status"] == 405:
                    methods = allowed_methods(self.fastapi_app, scope)
                    if methods:
                        out = [(k, v) for k, v in out if k.lower() != b"allow"]
                        out.append((b"allow", ", ".join(methods).encode()))
                message = {**message, "headers": out}
            await send(message)

        try:
            await self.app(scope, receive, guarded_send)
        except Exception as exc:
            if started:
                raise  # mid-response: aborting it is the only honest end
            fault = store_fault(exc)
            if fault is not None:
                self.faults.note(fault)
                log.error("%s %s: store fault: %s", scope["method"], scope["path"], fault)
                body = json.dumps(
                    {"detail": f"{fault}; nothing of this request was stored, retry later"}
                ).encode()
                await send(
                    _json_start(503, body, [(b"retry-after", str(STORE_RETRY_AFTER_S).encode())])
                )
            else:
                log.exception("%s %s: internal error", scope["method"], scope["path"])
                body = json.dumps(
                    {"detail": f"internal server error ({type(exc).__name__}); see the server log"}
                ).encode()
                await send(_json_start(500, body, []))
            await send({"type": "http.response.body", "body": body})
