"""API tokens: random, shown once, stored as SHA-256 digests, with ordered roles.

A presented token is found by looking up its digest (an indexed equality on the
``token_hash`` column): the secret is never compared character by character, so
the time an answer takes says nothing about how much of a guess was right.
"""

from __future__ import annotations

import hashlib
import secrets
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from typing import Literal

from sqlalchemy import select, update
from sqlalchemy.orm import Session

from ..errors import Invalid, NotFound
from .engine import begin_write
from .models import ApiTokenRow
from .store_util import iso, utcnow

Role = Literal["read", "producer", "admin"]
ROLE_RANK: dict[str, int] = {"read": 0, "producer": 1, "admin": 2}
TOKEN_PREFIX = "gate_"
#: ``token_urlsafe(32)`` gives 43 characters; the redacting log filter matches this shape.
TOKEN_PATTERN = TOKEN_PREFIX + r"[A-Za-z0-9_-]{43}"
MAX_NAME = 128
#: The largest id the ``INTEGER`` primary key holds on PostgreSQL.
MAX_ID = 2**31 - 1
#: ``last_used_at`` is written at most this often per token: a write per request would
#: put every read behind SQLite's one write lock.
LAST_USED_RESOLUTION = timedelta(seconds=60)


@dataclass(frozen=True)
class TokenInfo:
    """What may be shown about a token: everything but the secret (and its digest)."""

    id: int
    name: str
    role: str
    created_at: str
    last_used_at: str | None
    revoked_at: str | None


@dataclass(frozen=True)
class CreatedToken:
    info: TokenInfo
    #: the secret, returned once at creation and never stored
    token: str


def _digest(token: str) -> str:
    # Tokens carry 256 random bits, so a fast hash is enough: there is nothing to brute-force.
    return hashlib.sha256(token.encode("utf-8", errors="surrogatepass")).hexdigest()


def _aware(moment: datetime | None) -> datetime | None:
    if moment is not None and moment.tzinfo is None:  # SQLite hands back naive UTC
        return moment.replace(tzinfo=UTC)
    return moment


def _info(row: ApiTokenRow) -> TokenInfo:
    last_used, revoked = _aware(row.last_used_at), _aware(row.revoked_at)
    return TokenInfo(
        id=row.id,
        name=row.name,
        role=row.role,
        created_at=iso(row.created_at),
        last_used_at=iso(last_used) if last_used else None,
        revoked_at=iso(revoked) if revoked else None,
    )


def create_token(session: Session, role: str, name: str = "") -> CreatedToken:
    """Store a new token of ``role`` labelled ``name``; only its digest is kept."""
    if role not in ROLE_RANK:
        raise Invalid(f"role: must be one of {list(ROLE_RANK)}, got {role!r}")
    if len(name) > MAX_NAME:
        raise Invalid(f"name: at most {MAX_NAME} characters, got {len(name)}")
    if "\x00" in name:  # PostgreSQL refuses it in text (a 500 there, stored on SQLite)
        raise Invalid("name: holds a NUL character (U+0000), which the gate does not store")
    token = TOKEN_PREFIX + secrets.token_urlsafe(32)
    begin_write(session)
    row = ApiTokenRow(token_hash=_digest(token), role=role, name=name, created_at=utcnow())
    session.add(row)
    session.flush()
    info = _info(row)
    session.commit()
    return CreatedToken(info, token)


def create(session: Session, role: str, name: str = "") -> str:
    """Store a new token of ``role`` and return the secret (see `create_token`)."""
    return create_token(session, role, name).token


def list_tokens(session: Session, *, include_revoked: bool = False) -> list[TokenInfo]:
    query = select(ApiTokenRow).order_by(ApiTokenRow.id)
    if not include_revoked:
        query = query.where(ApiTokenRow.revoked_at.is_(None))
    return [_info(row) for row in session.scalars(query)]


def revoke(session: Session, token_id: int) -> TokenInfo:
    """Revoke the token ``token_id``; from the next request on it is refused.

    Revoking a revoked token is a no-op that answers the same. Unknown ids are NotFound.
    """
    if not 1 <= token_id <= MAX_ID:  # beyond the INTEGER key PostgreSQL raises, not misses
        raise NotFound(f"no token with id {token_id}")
    begin_write(session)
    row = session.get(ApiTokenRow, token_id)
    if row is None:
        session.rollback()
        raise NotFound(f"no token with id {token_id}")
    if row.revoked_at is None:
        row.revoked_at = utcnow()
    session.flush()
    info = _info(row)
    session.commit()
    return info


def authenticate(session: Session, token: str) -> str | None:
    """The role of an active ``token``, or None; notes when it was last used."""
    found = session.execute(
        select(ApiTokenRow.id, ApiTokenRow.role, ApiTokenRow.last_used_at).where(
            ApiTokenRow.token_hash == _digest(token), ApiTokenRow.revoked_at.is_(None)
        )
    ).one_or_none()
    if found is None:
        return None
    token_id, role, last_used = found
    now = utcnow()
    last_used = _aware(last_used)
    if last_used is None or now - last_used >= LAST_USED_RESOLUTION:
        begin_write(session)
        session.execute(
            update(ApiTokenRow).where(ApiTokenRow.id == token_id).values(last_used_at=now)
        )
        session.commit()
    return str(role)


def role_of(session: Session, token: str) -> str | None:
    """The role of an active ``token``, or None (a lookup that writes nothing)."""
    return session.scalars(
        select(ApiTokenRow.role).where(
            ApiTokenRow.token_hash == _digest(token), ApiTokenRow.revoked_at.is_(None)
        )
    ).one_or_none()


def any_configured(session: Session) -> bool:
    """Whether the store is out of open mode: an active token exists, or a revoked one
    that no admin released (`release_open_mode`). Once any token has existed, revoking
    the last one never opens the store by itself. Asked on every request that names a
    role, so a plain DBAPI query rather than an ORM select."""
    found = session.connection().exec_driver_sql(
        "SELECT EXISTS (SELECT 1 FROM api_tokens "
        "WHERE revoked_at IS NULL OR NOT open_mode_released)"
    )
    return bool(found.scalar())


def is_stored(session: Session, token: str) -> bool:
    """Whether ``token`` is a stored token, active or revoked (a lookup by digest)."""
    found = session.scalars(
        select(ApiTokenRow.id).where(ApiTokenRow.token_hash == _digest(token))
    ).first()
    return found is not None


def release_open_mode(session: Session) -> int:
    """Return the store to open mode, as an admin's explicit choice (``gate token
    open-mode --confirm``): every revoked token is released. Refused while a token is
    active (revoke it first). Returns how many tokens were released; a revoked token
    stays refused (401) whenever it is presented."""
    begin_write(session)
    active = session.scalars(select(ApiTokenRow.id).where(ApiTokenRow.revoked_at.is_(None))).all()
    if active:
        session.rollback()
        raise Invalid(
            f"{len(active)} active token(s) exist (ids {sorted(active)}): revoke them first "
            "(`gate token revoke ID`); open mode serves anyone on loopback without a token"
        )
    rows = session.scalars(
        select(ApiTokenRow).where(ApiTokenRow.open_mode_released.is_(False))
    ).all()
    for row in rows:
        row.open_mode_released = True
    session.commit()
    return len(rows)
