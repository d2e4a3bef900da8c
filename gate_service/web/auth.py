"""Signing in to the dashboard: a form that stores the token in a cookie, never the URL.

``POST /login`` takes the form body (``token``, ``next``), checks the token has at
least the ``read`` role, and sets it as the ``gate_token`` cookie: HttpOnly (no
script reads it), SameSite=Strict (no other site's page sends it), Secure when the
request came over HTTPS, path ``/``. The cookie counts for GET requests only (see
`api.deps`). ``POST /logout`` clears it.
"""

from __future__ import annotations

from typing import Annotated
from urllib.parse import parse_qs

from fastapi import APIRouter, Query, Request, Response
from fastapi.responses import HTMLResponse, RedirectResponse

from ..api.deps import TOKEN_COOKIE, DatabaseDep
from ..db import tokens
from .negotiation import PageRoute
from .render import login_page, safe_next

router = APIRouter(route_class=PageRoute, include_in_schema=False)

#: A form body is a token and a path; anything larger is not a login.
MAX_FORM_BYTES = 8192


def _open_mode(database: DatabaseDep) -> bool:
    with database.session() as session:
        return not tokens.any_configured(session)


@router.get("/login", response_class=HTMLResponse)
def login_form(
    request: Request,
    database: DatabaseDep,
    next_path: Annotated[str, Query(alias="next")] = "/",
) -> HTMLResponse:
    """The sign-in form (a POST form: the token never enters a URL)."""
    return login_page(
        request,
        status_code=200,
        message=None,
        next_path=next_path,
        open_mode=_open_mode(database),
    )


@router.post("/login", response_class=HTMLResponse)
async def login(request: Request, database: DatabaseDep) -> Response:
    """Check the posted token and keep it in the HttpOnly, SameSite=Strict cookie."""
    body = await request.body()
    if len(body) > MAX_FORM_BYTES:
        return login_page(
            request, status_code=413, message="form too large", next_path="/", open_mode=False
        )
    form = parse_qs(body.decode("utf-8", errors="replace"), keep_blank_values=True)
    token = (form.get("token") or [""])[0].strip()
    target = safe_next((form.get("next") or ["/"])[0])
    with database.session() as session:
        open_mode = not tokens.any_configured(session)
        role = tokens.role_of(session, token) if token else None
    if open_mode:
        return RedirectResponse(target, status_code=303)
    if role is None or tokens.ROLE_RANK[role] < tokens.ROLE_RANK["read"]:
        message = "unknown or revoked token" if token else "enter a token"
        return login_page(
            request, status_code=401, message=message, next_path=target, open_mode=False
        )
    response = RedirectResponse(target, status_code=303)
    response.set_cookie(
        TOKEN_COOKIE,
        token,
        httponly=True,
        samesite="strict",
        secure=request.url.scheme == "https",
        path="/",
    )
    return response


@router.post("/logout")
def logout() -> Response:
    """Forget the cookie."""
    response = RedirectResponse("/login", status_code=303)
    response.delete_cookie(TOKEN_COOKIE, path="/", httponly=True, samesite="strict")
    return response
