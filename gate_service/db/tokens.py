"""API tokens: random, shown once, stored as SHA-256 digests, with ordered roles."""

from __future__ import annotations

import hashlib
import secrets
from typing import Literal

from sqlalchemy import exists, select
from sqlalchemy.orm import Session

from ..errors import Invalid
from .engine import begin_write
from .models import ApiTokenRow
from .store_util import utcnow

Role = Literal["read", "producer", "admin"]
ROLE_RANK: dict[str, int] = {"read": 0, "producer": 1, "admin": 2}
TOKEN_PREFIX = "gate_"


def _digest(token: str) -> str:
    # Tokens carry 256 random bits, so a fast hash is enough: there is nothing to brute-force.
    return hashlib.sha256(token.encode()).hexdigest()


def create(session: Session, role: str, name: str = "") -> str:
    """Store a new token of ``role`` and return it; only its digest is kept."""
    if role not in ROLE_RANK:
        raise Invalid(f"role: must be one of {list(ROLE_RANK)}, got {role!r}")
    token = TOKEN_PREFIX + secrets.token_urlsafe(32)
    begin_write(session)
    session.add(ApiTokenRow(token_hash=_digest(token), role=role, name=name, created_at=utcnow()))
    session.commit()
    return token


def role_of(session: Session, token: str) -> str | None:
    return session.scalars(
        select(ApiTokenRow.role).where(
            ApiTokenRow.token_hash == _digest(token), ApiTokenRow.revoked_at.is_(None)
        )
    ).one_or_none()


def any_configured(session: Session) -> bool:
    return bool(session.scalar(select(exists().where(ApiTokenRow.revoked_at.is_(None)))))
