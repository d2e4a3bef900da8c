"""Route classes of the pages: HTML errors, and paths shared with the JSON API.

``/claims/{name}`` and ``/experiments/{name}`` are both a page and an API route. A
`NegotiatedPageRoute` only matches a request whose ``Accept`` header prefers
``text/html`` over JSON (a browser's does; httpx's ``*/*`` does not), so every
other request falls through to the API route registered after it.

Both classes turn the errors of a page (401/403 without a usable token, 404, 422)
into HTML pages with the same status: the login form, or a short explanation.
"""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from typing import Any

from fastapi import HTTPException, Request, Response
from fastapi.exceptions import RequestValidationError
from fastapi.routing import APIRoute
from starlette.routing import Match
from starlette.types import Scope

from ..errors import GateError
from .render import error_page


def _quality(part: str) -> tuple[str, float]:
    media, *params = (piece.strip() for piece in part.split(";"))
    q = 1.0
    for param in params:
        key, _, value = param.partition("=")
        if key.strip() == "q":
            try:
                q = float(value)
            except ValueError:
                q = 0.0
    return media.lower(), q


def prefers_html(accept: str | None) -> bool:
    """Whether an ``Accept`` header asks for ``text/html`` at least as much as for JSON."""
    if not accept:
        return False
    weights: dict[str, float] = {}
    for part in accept.split(","):
        if part.strip():
            media, q = _quality(part)
            weights[media] = max(q, weights.get(media, 0.0))
    html = weights.get("text/html", 0.0)
    if html <= 0.0:
        return False
    json = weights.get(
        "application/json", weights.get("application/*", weights.get("*/*", 0.0))
    )
    return html >= json


def _accept(scope: Scope) -> str | None:
    for key, value in scope.get("headers", ()):
        if key == b"accept":
            text: str = value.decode("latin-1")
            return text
    return None


Handler = Callable[[Request], Coroutine[Any, Any, Response]]


class PageRoute(APIRoute):
    """A page: its 401/403/404/422 become HTML pages (`render.error_page`)."""

    def get_route_handler(self) -> Handler:
        handler = super().get_route_handler()

        async def page_handler(request: Request) -> Response:
            try:
                return await handler(request)
            except HTTPException as exc:
                return error_page(request, exc.status_code, str(exc.detail))
            except GateError as exc:
                return error_page(request, exc.status_code, str(exc.detail))
            except RequestValidationError as exc:
                lines = [
                    f"{'.'.join(str(p) for p in e.get('loc', ()))}: {e.get('msg')}"
                    for e in exc.errors()
                ]
                return error_page(request, 422, "; ".join(lines))

        return page_handler


class NegotiatedPageRoute(PageRoute):
    """A page at a path the JSON API also serves: matches only requests wanting HTML."""

    def matches(self, scope: Scope) -> tuple[Match, Scope]:
        if scope.get("type") == "http" and not prefers_html(_accept(scope)):
            return Match.NONE, {}
        return super().matches(scope)
