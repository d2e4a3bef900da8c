"""Token management for admins: create, list, revoke (the same as ``gate token``)."""

from __future__ import annotations

from dataclasses import asdict
from typing import Annotated

from fastapi import APIRouter, Path, Query

from schemas.tokens import CreatedToken, TokenInfo, TokenList, TokenRequest

from ...db import tokens
from ..deps import AdminRole, SessionDep
from ..errors_doc import errors

router = APIRouter(
    prefix="/tokens",
    tags=["tokens"],
    dependencies=[AdminRole],
    responses=errors(401, 403, 422),
)


@router.post("", status_code=201, responses=errors(413))
def create_token(body: TokenRequest, session: SessionDep) -> CreatedToken:
    """Create a token and answer its secret, this once (only its digest is stored)."""
    created = tokens.create_token(session, body.role, body.name)
    return CreatedToken(token=created.token, info=TokenInfo(**asdict(created.info)))


@router.get("")
def list_tokens(
    session: SessionDep,
    include_revoked: Annotated[bool, Query(description="also list revoked tokens")] = False,
) -> TokenList:
    """The stored tokens (id, name, role, created, last used), never their secrets."""
    found = tokens.list_tokens(session, include_revoked=include_revoked)
    return TokenList(tokens=[TokenInfo(**asdict(info)) for info in found])


@router.delete("/{token_id}", responses=errors(404, notes={404: "No token has this id"}))
def revoke_token(
    token_id: Annotated[int, Path(ge=1, le=2**31 - 1, description="the token's id")],
    session: SessionDep,
) -> TokenInfo:
    """Revoke a token: every request presenting it from now on is refused (401)."""
    return TokenInfo(**asdict(tokens.revoke(session, token_id)))
