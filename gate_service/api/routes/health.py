from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse
from sqlalchemy import text

from schemas.responses import Health

from ... import __version__
from ...db.migrate import current_revision, head_revision
from ..deps import SessionDep
from ..errors_doc import errors
from ..faults import STORE_RETRY_AFTER_S, store_fault

router = APIRouter(tags=["health"], responses=errors(422))

#: Below this much free space on a SQLite database's file system, /healthz reports a fault
#: (a write needs room for its journal/WAL frames; a full disk fails every write).
MIN_FREE_BYTES = 1024 * 1024


def free_space_fault(engine: Any) -> str | None:
    """The free-space check of a SQLite file store: a fault when the file system holding
    the database has less than `MIN_FREE_BYTES` free (None for PostgreSQL, in-memory)."""
    url = engine.url
    if url.get_backend_name() != "sqlite" or not url.database or url.database == ":memory:":
        return None
    folder = Path(url.database).resolve().parent
    try:
        stats = os.statvfs(folder)
    except OSError as exc:
        return f"the SQLite store's folder cannot be checked: {exc.strerror or exc}"
    free = stats.f_bavail * stats.f_frsize
    if free < MIN_FREE_BYTES:
        return f"the SQLite store's disk is full: {free} bytes free in {folder}"
    return None


@router.get(
    "/healthz",
    response_model=Health,
    responses=errors(503, notes={503: "The store is at fault: detail says how (see above)"}),
)
def healthz(request: Request, session: SessionDep) -> Any:
    """Liveness and the store's health (no auth): the database answers ``SELECT 1``, a
    SQLite file's disk has at least 1 MiB free, and no request met a store fault (a full
    disk, a lost connection) in the last minute with no successful write since. A fault
    is a 503 whose ``detail`` says what it is."""
    bind = session.get_bind()
    revision: str | None = None
    fault: str | None = None
    try:
        session.execute(text("SELECT 1"))
        revision = current_revision(bind)  # type: ignore[arg-type]
    except Exception as exc:
        fault = store_fault(exc)
        if fault is None:
            raise
    fault = fault or free_space_fault(bind) or request.app.state.store_faults.recent()
    if fault is not None:
        return JSONResponse(
            {"detail": f"the store is at fault: {fault}"},
            status_code=503,
            headers={"Retry-After": str(STORE_RETRY_AFTER_S)},
        )
    return Health(
        status="ok",
        database=bind.dialect.name,
        schema_revision=revision,
        schema_current=revision == head_revision(),
        gate_version=__version__,
        claim_time_limit_s=request.app.state.settings.claim_time_limit_s,
    )
