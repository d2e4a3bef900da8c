"""Dependencies shared by the routers: a session per request and role checks."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated, Any

from fastapi import Depends, Header, HTTPException, Request
from sqlalchemy.orm import Session

from ..db import tokens
from ..db.engine import Database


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


def require(role: tokens.Role) -> Any:
    """A dependency that admits a request when its bearer token has at least ``role``.

    While no token exists the service is in open mode, and the CLI has bound it to
    loopback only; once any token exists, every route that declares a role needs one.
    """

    def check(
        database: Annotated[Database, Depends(get_database)],
        authorization: Annotated[str | None, Header()] = None,
    ) -> None:
        # A session of its own, so the route's session starts with no read transaction open.
        with database.session() as session:
            _check(session, authorization)

    def _check(session: Session, authorization: str | None) -> None:
        if not tokens.any_configured(session):
            return
        if authorization is None or not authorization.lower().startswith("bearer "):
            raise HTTPException(
                401,
                f"this route needs a bearer token with role {role!r} or higher",
                headers={"WWW-Authenticate": "Bearer"},
            )
        found = tokens.role_of(session, authorization[7:].strip())
        if found is None:
            raise HTTPException(
                401, "unknown or revoked token", headers={"WWW-Authenticate": "Bearer"}
            )
        if tokens.ROLE_RANK[found] < tokens.ROLE_RANK[role]:
            raise HTTPException(403, f"this route needs role {role!r}; the token has {found!r}")

    return Depends(check)


ReadRole = require("read")
ProducerRole = require("producer")
AdminRole = require("admin")
