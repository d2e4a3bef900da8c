"""ASGI middlewares that bound request bodies before any route reads them: 413 to a
body over the size limit (before it is buffered), 408 to one that does not arrive whole
within the body timeout (``GATE_BODY_TIMEOUT_S``), 422 to a JSON body nested deeper than
`MAX_JSON_DEPTH` or holding a string or an integer the service cannot keep."""

from __future__ import annotations

import json
import re
import time
from typing import Any

import anyio
from starlette.exceptions import HTTPException
from starlette.responses import JSONResponse

from schemas.jsonbody import MAX_JSON_DEPTH, json_body_errors

Scope = dict[str, Any]
#: How much of an oversized upload is read and dropped before the 413 is sent.
DRAIN_BYTES = 256 * 1024 * 1024


#: The default of ``GATE_BODY_TIMEOUT_S`` (settings.body_timeout_s).
BODY_TIMEOUT_S = 120.0


class BodyLimitMiddleware:
    """413 past ``max_bytes``; 408 (and the connection closed) when the whole body has not
    arrived ``timeout_s`` seconds after the request began: uvicorn bounds only idle
    kept-alive connections, so a client sending one byte every few seconds held its
    connection (and a task) open for as long as it liked."""

    def __init__(self, app: Any, max_bytes: int, timeout_s: float = BODY_TIMEOUT_S) -> None:
        self.app = app
        self.max_bytes = max_bytes
        self.timeout_s = timeout_s

    async def _drain(self, receive: Any) -> None:
        """Read (and drop) what the client is still uploading, up to `DRAIN_BYTES`.

        Closing a connection with unread bytes in its receive buffer makes the kernel
        send a reset, which can destroy the 413 before the client reads it ("peer
        closed connection"); reading the rest first lets the answer arrive. Nothing is
        kept, and past `DRAIN_BYTES` the connection is closed regardless.
        """
        drained = 0
        while drained <= DRAIN_BYTES:
            message = await receive()
            if message["type"] != "http.request":
                return
            drained += len(message.get("body", b""))
            if not message.get("more_body", False):
                return

    async def _reject(self, send: Any) -> None:
        body = json.dumps(
            {"detail": f"request body exceeds the limit of {self.max_bytes} bytes"}
        ).encode()
        await send(
            {
                "type": "http.response.start",
                "status": 413,
                # a sized body (not chunked) reaches a client that is still uploading whole
                "headers": [
                    (b"content-type", b"application/json"),
                    (b"content-length", str(len(body)).encode()),
                    (b"connection", b"close"),
                ],
            }
        )
        await send({"type": "http.response.body", "body": body})

    async def __call__(self, scope: Scope, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        for name, value in scope.get("headers", []):
            if name == b"content-length" and value.isdigit() and int(value) > self.max_bytes:
                await self._drain(receive)
                await self._reject(send)
                return
        seen = 0
        deadline = time.monotonic() + self.timeout_s
        body_done = False
        timed_out = False

        async def limited_receive() -> Any:
            nonlocal seen, body_done, timed_out
            if body_done:  # after the body: only the disconnect, which may come any time
                return await receive()
            try:
                with anyio.fail_after(max(0.0, deadline - time.monotonic())):
                    message = await receive()
            except TimeoutError:
                timed_out = True
                raise HTTPException(
                    408,
                    f"the request body did not arrive within {self.timeout_s:g} s "
                    "(GATE_BODY_TIMEOUT_S); the connection is closed",
                ) from None
            if message["type"] != "http.request" or not message.get("more_body", False):
                body_done = True
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.max_bytes:
                    # FastAPI re-raises HTTPExceptions from body reading as they are.
                    raise HTTPException(
                        413, f"request body exceeds the limit of {self.max_bytes} bytes"
                    )
            return message

        async def closing_send(message: Any) -> None:
            if timed_out and message["type"] == "http.response.start":
                headers = [(k, v) for k, v in message.get("headers", []) if k != b"connection"]
                message = {**message, "headers": [*headers, (b"connection", b"close")]}
            await send(message)

        await self.app(scope, limited_receive, closing_send)


#: Methods whose body a route reads.
_BODY_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})


def _is_json(scope: Scope) -> bool:
    """Whether the routes will read the body as JSON: a JSON media type, or none at all
    (FastAPI and the results route parse a body without a content type as JSON)."""
    for name, value in scope.get("headers", []):
        if name == b"content-type":
            media = value.split(b";", 1)[0].strip().lower()
            return media == b"application/json" or media.endswith(b"+json")
    return True


#: Routes whose handler runs the same checks on the raw body itself, so the guard passes
#: them by: ``POST /experiments/{name}/results`` hands its bytes to the store, whose
#: compiled decoder accepts nothing `json_body_errors` refuses (it refuses invalid UTF-8
#: and lone surrogates, its fixed schema bounds the depth, a 19-digit literal sends the
#: batch the slow way) and whose slow way runs `json_body_errors` first
#: (``gate_service.ingest.batch.prepare_batch``). A batch is the largest body the service
#: takes and scanning it here cost as much as a tenth of its ingest.
#: The path of that route, ``{name}`` one segment (uvicorn gives the path percent-decoded,
#: as the router sees it).
BATCH_PATH = re.compile(r"/experiments/(?P<name>[^/]+)/results")
SELF_GUARDED = (("POST", BATCH_PATH),)


def _self_guarded(scope: Scope) -> bool:
    method, path = scope["method"], scope["path"]
    return any(method == m and pattern.fullmatch(path) for m, pattern in SELF_GUARDED)


class JsonBodyGuardMiddleware:
    """Answers 422 to a JSON body that is nested deeper than ``max_depth``, holds a string
    UTF-8 cannot encode (a lone surrogate) or an integer beyond 64 bits, before any route
    parses or stores it (``schemas.jsonbody.json_body_errors``; errors are located like
    pydantic's, ``{"loc": ["body", "rows", 0, "unit", "source"], ...}``).

    It sits inside `BodyLimitMiddleware`, so what it buffers is already bounded; the route
    then reads the same bytes.
    """

    def __init__(self, app: Any, max_depth: int = MAX_JSON_DEPTH) -> None:
        self.app = app
        self.max_depth = max_depth

    async def __call__(self, scope: Scope, receive: Any, send: Any) -> None:
        if (
            scope["type"] != "http"
            or scope["method"] not in _BODY_METHODS
            or not _is_json(scope)
            or _self_guarded(scope)
        ):
            await self.app(scope, receive, send)
            return
        chunks: list[bytes] = []
        try:
            while True:
                message = await receive()
                if message["type"] != "http.request":
                    break  # the client went away: let the app see the disconnect
                chunks.append(message.get("body", b""))
                if not message.get("more_body", False):
                    break
        except HTTPException as exc:  # the body limit, raised by the receive it wraps
            await JSONResponse({"detail": exc.detail}, exc.status_code)(scope, receive, send)
            return
        body = b"".join(chunks)
        errors = json_body_errors(body, max_depth=self.max_depth) if body else []
        if errors:
            await JSONResponse({"detail": errors}, 422)(scope, receive, send)
            return
        replayed = False

        async def replay() -> Any:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)
