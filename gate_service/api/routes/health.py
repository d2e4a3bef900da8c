from __future__ import annotations

from fastapi import APIRouter
from sqlalchemy import text

from schemas.responses import Health

from ... import __version__
from ...db.migrate import current_revision, head_revision
from ..deps import SessionDep
from ..errors_doc import errors

router = APIRouter(tags=["health"], responses=errors(422))


@router.get("/healthz")
def healthz(session: SessionDep) -> Health:
    """Liveness and database reachability (no auth)."""
    session.execute(text("SELECT 1"))
    revision = current_revision(session.get_bind())  # type: ignore[arg-type]
    return Health(
        status="ok",
        database=session.get_bind().dialect.name,
        schema_revision=revision,
        schema_current=revision == head_revision(),
        gate_version=__version__,
    )
