"""The claim page's one write: the admin's re-evaluate button of a stale verdict.

Every other write needs the bearer header (`api.deps`: the dashboard's cookie counts
for GET and HEAD only, so no page can be made to post). This button is the one form
that posts with the cookie, and it is held to more than that cookie:

- the cookie's (or a bearer header's) token must be an active ``admin`` token: open
  mode shows no button (the page's command works there without a token);
- the form carries the page's *form check*, an HMAC-SHA256 keyed by that token over
  the claim's name (`form_check`), compared in constant time: another site's page
  cannot know it, even where a browser sent the cookie along;
- the security middleware refuses a cross-origin write (``Origin``,
  ``Sec-Fetch-Site``) before any route, and the cookie is SameSite=Strict.

The evaluation runs as ``POST /claims/{name}/evaluate``'s does (`service.evaluate` in
the evaluation pool, under its time limit); the answer is a 303 back to the claim page.
"""

from __future__ import annotations

import hashlib
import hmac
from urllib.parse import parse_qs

from fastapi import APIRouter, Request, Response
from fastapi.responses import RedirectResponse
from starlette.concurrency import run_in_threadpool

from ..api.deps import TOKEN_COOKIE, DatabaseDep
from ..api.evaluating import in_pool
from ..db import tokens
from ..db.engine import Database
from ..errors import GateError
from ..verdicts import service
from .negotiation import PageRoute

router = APIRouter(route_class=PageRoute, include_in_schema=False)

#: A form body is the check and nothing more.
MAX_FORM_BYTES = 1024


class Forbidden(GateError):
    status_code = 403


def form_check(token: str, claim: str) -> str:
    """The hidden field of the re-evaluate form: HMAC-SHA256(token, 'reevaluate:' + claim)."""
    message = f"reevaluate:{claim}".encode()
    return hmac.new(token.encode(), message, hashlib.sha256).hexdigest()


def presented_token(request: Request) -> str | None:
    """The bearer header's token, else the dashboard cookie's (whatever the method)."""
    header = request.headers.get("authorization")
    if header is not None:
        return header[7:].strip() if header.lower().startswith("bearer ") else None
    return request.cookies.get(TOKEN_COOKIE) or None


def admin_token(database: Database, token: str | None) -> str | None:
    """`token` if it is an active admin token (open mode has none), else None."""
    if token is None:
        return None
    with database.session() as session:
        if not tokens.any_configured(session):
            return None
        role = tokens.role_of(session, token)
    return token if role == "admin" else None


@router.post("/claims/{name}/reevaluate")
async def reevaluate(name: str, request: Request, database: DatabaseDep) -> Response:
    """Re-evaluate the claim's latest version on the current data, then show its page."""
    body = await request.body()
    if len(body) > MAX_FORM_BYTES:
        raise Forbidden("form too large")
    token = await run_in_threadpool(admin_token, database, presented_token(request))
    if token is None:
        raise Forbidden(
            "the re-evaluate button needs a signed-in admin token; without one, run the "
            "command the claim page shows"
        )
    form = parse_qs(body.decode("utf-8", errors="replace"))
    check = (form.get("check") or [""])[0]
    if not hmac.compare_digest(check, form_check(token, name)):
        raise Forbidden("check: the form's check does not match; reload the claim page")
    await in_pool(request, lambda pool: service.evaluate(database, name, pool))
    return RedirectResponse(f"/claims/{name}", status_code=303)
