"""Jinja2 templates of the pages (shipped in the package, autoescaped) and error pages."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from fastapi import Request
from fastapi.responses import HTMLResponse
from jinja2 import Environment, PackageLoader, StrictUndefined, select_autoescape

from .. import __version__
from ..api.deps import TOKEN_COOKIE

ENVIRONMENT = Environment(
    loader=PackageLoader("gate_service.web", "templates"),
    autoescape=select_autoescape(["html"]),
    undefined=StrictUndefined,
    trim_blocks=True,
    lstrip_blocks=True,
)


def safe_next(target: str | None) -> str:
    """A local path to return to after logging in: anything else becomes ``/``."""
    if not target or not target.startswith("/") or target.startswith(("//", "/\\")):
        return "/"
    return target


def here(request: Request) -> str:
    """The path and query of this request (what the login form returns to)."""
    query = request.url.query
    return request.url.path + (f"?{query}" if query else "")


def page(
    request: Request, template: str, context: Mapping[str, Any], *, status_code: int = 200
) -> HTMLResponse:
    """`template` rendered with `context` (plus the version and whether a cookie is set)."""
    body = ENVIRONMENT.get_template(template).render(
        gate_version=__version__,
        logged_in=TOKEN_COOKIE in request.cookies,
        **context,
    )
    return HTMLResponse(body, status_code=status_code, headers={"cache-control": "no-store"})


def login_page(
    request: Request, *, status_code: int, message: str | None, next_path: str, open_mode: bool
) -> HTMLResponse:
    context = {
        "title": "Sign in",
        "message": message,
        "next_path": safe_next(next_path),
        "open_mode": open_mode,
    }
    return page(request, "login.html", context, status_code=status_code)


def error_page(request: Request, status_code: int, message: str) -> HTMLResponse:
    """The page of a failed page request: the login form for 401/403, else the reason."""
    if status_code in (401, 403):
        return login_page(
            request,
            status_code=status_code,
            message=message,
            next_path=here(request),
            open_mode=False,
        )
    context = {"title": f"{status_code}", "message": message}
    return page(request, "error.html", context, status_code=status_code)
