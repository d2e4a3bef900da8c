"""Dependencies shared by the routers: a session per request and role checks.

Auth reads the bearer token of the ``Authorization`` header. A browser on the dashboard
sends the token as the ``gate_token`` cookie instead (set by ``POST /login``: HttpOnly,
SameSite=Strict), and that cookie counts for GET and HEAD requests only: a request that
changes something always needs the header, so a page can never be made to post. The one
exception is the claim page's re-evaluate button (`gate_service.web.actions`), which
also needs an admin token and the page's form check, an HMAC keyed by that token.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated, Any

from fastapi import Depends, Header, HTTPException, Request
from sqlalchemy.orm import Session

from ..db import tokens
from ..db.engine import Database
from .security import open_mode_allowed


def get_database(request: Request) -> Database:
    database: Database = request.app.state.database
    return database


def get_session(database: Annotated[Database, Depends(get_database)]) -> Iterator[Session]:
    session = database.session()
    try:
        yield session
    finally:
        session.close()


SessionDep = Annotated[Session, Depends(get_session)]
DatabaseDep = Annotated[Database, Depends(get_database)]


#: The cookie that carries a dashboard visitor's token (never the URL).
TOKEN_COOKIE = "gate_token"
#: The methods for which the cookie counts: those that change nothing.
COOKIE_METHODS = frozenset({"GET", "HEAD"})


def request_token(request: Request, authorization: str | None) -> str | None:
    """The token a request presents: the bearer header, else (GET/HEAD only) the cookie."""
    if authorization is not None:
        if not authorization.lower().startswith("bearer "):
            return None
        return authorization[7:].strip()
    if request.method in COOKIE_METHODS:
        return request.cookies.get(TOKEN_COOKIE) or None
    return None


def authorise(
    session: Session, token: str | None, role: tokens.Role, *, open_allowed: bool = True
) -> None:
    """Admit a request presenting ``token`` to a route needing ``role``, or raise 401/403.

    While no token has existed (or an admin released them all: `gate token open-mode
    --confirm`) the service is in open mode, and the CLI has bound it to loopback only;
    otherwise every route that declares a role needs one. A revoked token is 401 always.
    ``open_allowed`` is False where the service listens on another address: revoking
    the last token there must not open it to everyone (every request is 401 instead).
    The token is found by its digest (`tokens.authenticate`), never compared as text.
    """
    if not tokens.any_configured(session):
        if token is not None and tokens.is_stored(session, token):
            # open mode (an admin released the revoked tokens): a revoked token is still
            # refused whenever it is presented
            raise HTTPException(
                401, "unknown or revoked token", headers={"WWW-Authenticate": "Bearer"}
            )
        if open_allowed:
            return
        raise HTTPException(
            401,
            "no active token exists and the service is not on loopback, so it serves no "
            "one: create one with `gate token create --role admin`",
            headers={"WWW-Authenticate": "Bearer"},
        )
    if token is None:
        raise HTTPException(
            401,
            f"this route needs a bearer token with role {role!r} or higher",
            headers={"WWW-Authenticate": "Bearer"},
        )
    found = tokens.authenticate(session, token)
    if found is None:
        raise HTTPException(401, "unknown or revoked token", headers={"WWW-Authenticate": "Bearer"})
    if tokens.ROLE_RANK[found] < tokens.ROLE_RANK[role]:
        raise HTTPException(403, f"this route needs role {role!r}; the token has {found!r}")


def require(role: tokens.Role) -> Any:
    """A dependency that admits a request when its token has at least ``role``
    (see `authorise`; the token is read by `request_token`)."""

    def check(
        request: Request,
        database: Annotated[Database, Depends(get_database)],
        authorization: Annotated[str | None, Header()] = None,
    ) -> None:
        # A session of its own, so the route's session starts with no read transaction open.
        open_allowed = open_mode_allowed(request.app.state.settings)
        with database.session() as session:
            authorise(
                session, request_token(request, authorization), role, open_allowed=open_allowed
            )

    return Depends(check)


ReadRole = require("read")
ProducerRole = require("producer")
AdminRole = require("admin")
