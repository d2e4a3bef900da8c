"""API tokens as the admin routes show them: never the secret, except once at creation."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import ConfigDict, Field

from ._base import NoNul, WireModel

Role = Literal["read", "producer", "admin"]


class TokenRequest(WireModel):
    """``POST /tokens``: the role and a label of a new token."""

    model_config = ConfigDict(
        json_schema_extra={"examples": [{"role": "producer", "name": "lab-cluster"}]}
    )

    role: Role = Field(description="read < producer < admin; a role admits every lower one")
    name: Annotated[str, NoNul] = Field(
        default="",
        max_length=128,
        description="a label to recognise the token by in `gate token list`",
    )


class TokenInfo(WireModel):
    """A stored token: everything but its secret."""

    id: int = Field(description="the id `gate token revoke` and `DELETE /tokens/{id}` take")
    name: str = Field(description="the label given at creation")
    role: Role = Field(description="the token's role")
    created_at: str = Field(description="when it was created (UTC, ISO 8601)")
    last_used_at: str | None = Field(
        description="when a request last presented it (to the minute); null if never"
    )
    revoked_at: str | None = Field(description="when it was revoked; null while active")


class CreatedToken(WireModel):
    """``POST /tokens``: the new token's secret, shown this once, and its record."""

    token: str = Field(description="the bearer token; only its digest is stored")
    info: TokenInfo = Field(description="the stored record")


class TokenList(WireModel):
    """``GET /tokens``: the stored tokens, oldest first."""

    tokens: list[TokenInfo] = Field(description="active tokens (and revoked ones if asked)")
