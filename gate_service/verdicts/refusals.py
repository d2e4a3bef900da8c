"""Refused claims: the latest refusal of each claim name, kept for its page.

A refused claim (``POST /claims`` answered 422 for a spec that parsed: a guard, a spec
its experiment cannot answer, a cost over the time limit) stores no claim version, so
its page had nothing to show. The refusal, its spec and its reason are kept (the latest
per name); keeping it never changes the answer, which stays the 422.
"""

from __future__ import annotations

import logging
from typing import Any

from sqlalchemy.exc import SQLAlchemyError

from schemas import ClaimSpec

from ..db import claims as claim_store
from ..db.claims import StoredRefusal
from ..db.engine import Database
from ..db.store_util import utcnow

log = logging.getLogger(__name__)


def reason_text(detail: Any) -> str:
    """A refusal's ``detail`` (a message, or a list of located errors) as one line."""
    if isinstance(detail, str):
        return detail
    if isinstance(detail, list):
        parts = []
        for item in detail:
            if isinstance(item, dict):
                where = ".".join(str(p) for p in item.get("loc", ()))
                parts.append(f"{where}: {item.get('msg')}" if where else str(item.get("msg")))
            else:
                parts.append(str(item))
        return "; ".join(parts)
    return str(detail)


def record(database: Database, spec: ClaimSpec, detail: Any) -> None:
    """Keep `spec`'s refusal (`detail`: the 422's); a failure to keep it is logged, never
    raised (the caller answers the refusal either way)."""
    try:
        with database.session() as session:
            claim_store.record_refusal(session, spec, reason_text(detail), utcnow())
            session.commit()
    except SQLAlchemyError as exc:  # e.g. two refusals of one new name at once
        log.warning("refusal of claim %s not kept: %s", spec.name, exc)


def get(database: Database, name: str) -> StoredRefusal | None:
    """The latest refusal of claim `name`, or None."""
    with database.session() as session:
        return claim_store.refusal(session, name)


def list_all(database: Database) -> list[StoredRefusal]:
    """The latest refusal of every claim name, by name."""
    with database.session() as session:
        return claim_store.refusals(session)
