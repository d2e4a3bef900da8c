from __future__ import annotations

import logging
from collections.abc import Iterator
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Header, HTTPException, Query, Request
from fastapi.responses import StreamingResponse
from starlette.concurrency import run_in_threadpool

from schemas import MAX_BATCH_ROWS, IngestResponse, ResultBatch, UnitTable
from schemas.responses import ResultsPage, StoredKey, StoredKeys, StoredResult

from ...db import experiments, results
from ..csv_export import ExportFailed, csv_chunks
from ..deps import ReadRole, SessionDep, authorise, request_token
from ..docs import raw_json_body
from ..errors_doc import errors
from ..query import Cursor
from ..security import open_mode_allowed

log = logging.getLogger(__name__)

router = APIRouter(
    prefix="/experiments/{name}",
    tags=["results"],
    responses=errors(
        401, 403, 404, 422, notes={404: "The experiment named in the path is not registered"}
    ),
)


@router.post(
    "/results",
    # the store parses the raw bytes itself; the body is still documented as a ResultBatch
    openapi_extra=raw_json_body(ResultBatch),
    responses=errors(
        409,
        413,
        notes={
            409: "A row's key is stored (or repeated in the batch) with other values, or its "
            "covariates differ from the unit's stored ones; detail names the keys and "
            "nothing of the batch was stored"
        },
    ),
)
async def post_results(
    name: str,
    request: Request,
    dry_run: Annotated[
        bool,
        Query(
            description="check the batch exactly as a real post would (including against "
            "stored rows) and answer the counts it would give, but store nothing"
        ),
    ] = False,
    authorization: Annotated[str | None, Header()] = None,
) -> IngestResponse:
    """Ingest a batch (≤ 10,000 rows) in one transaction: all rows land or none.

    Identical re-posts count as duplicates; the same key with other values is 409.
    ``dry_run=true`` checks and counts without storing (``gate import`` checks every
    batch of a file this way before posting any).
    """
    return await _admit_and_ingest(
        request.app, request_token(request, authorization), name, await request.body(), dry_run
    )


async def _admit_and_ingest(
    app: Any, token: str | None, name: str, body: bytes, dry_run: bool
) -> IngestResponse:
    """The role check (ProducerRole's), the store's session and the ingest itself in one
    worker-thread call and one session: as dependencies they were four hand-offs between
    the event loop and the thread pool per batch, each waiting for a core on a busy
    machine. The ingest begins its own write transaction (`begin_write` ends the check's
    read first). The raw bytes go to the store, which parses them once against the
    experiment (and runs the body guard's checks itself: `limits.SELF_GUARDED`)."""
    database = app.state.database
    open_allowed = open_mode_allowed(app.state.settings)

    def admit_and_ingest() -> IngestResponse:
        with database.session() as session:
            authorise(session, token, "producer", open_allowed=open_allowed)
            return results.ingest(session, name, body, dry_run=dry_run)

    return await run_in_threadpool(admit_and_ingest)


def _csv_response(session: SessionDep, name: str, raw: bool) -> StreamingResponse:
    """The CSV stream; its first chunk is made before the response starts, so a row that
    cannot be written there is a JSON 500 naming it, and a later one aborts the stream."""
    _, spec = experiments.require(session, name)  # 404 before the stream starts
    chunks = csv_chunks(spec, results.iter_rows(session, name), raw=raw)
    try:
        first = next(chunks)
    except ExportFailed as exc:
        log.error("CSV export of %s refused: %s", name, exc)
        raise HTTPException(500, f"the CSV export of {name} failed: {exc}") from exc

    def body() -> Iterator[bytes]:
        yield first
        try:
            yield from chunks
        except ExportFailed as exc:
            # Re-raised: the server then closes the connection before the final chunk,
            # so the client sees an incomplete response, never a clean truncated 200.
            log.error("CSV export of %s aborted midway: %s", name, exc)
            raise

    return StreamingResponse(
        body(),
        media_type="text/csv",
        headers={"content-disposition": f'attachment; filename="{name}.csv"'},
    )


@router.get(
    "/results",
    dependencies=[ReadRole],
    response_model=ResultsPage,
    responses={
        200: {
            "content": {"text/csv": {"schema": {"type": "string"}}},
            "description": "a page of rows as JSON, or with ?format=csv every row as CSV",
        }
    },
)
def get_results(
    name: str,
    session: SessionDep,
    format: Literal["json", "csv"] = "json",
    after: Cursor = 0,
    limit: Annotated[int, Query(ge=1, le=MAX_BATCH_ROWS)] = 1000,
    raw: Annotated[
        bool,
        Query(
            description="csv only: write every cell verbatim, for programs; by default a "
            "text cell starting with =, +, -, @, a tab, a carriage return or ' gets a "
            "leading ' so no spreadsheet runs it as a formula (docs/csv.md)"
        ),
    ] = False,
) -> ResultsPage | StreamingResponse:
    """Stored rows, paginated by cursor; ``?format=csv`` streams every row as CSV.

    The CSV neutralises formula-like text cells unless ``raw=true``; a stream that fails
    midway is aborted (the client sees an incomplete response), see docs/csv.md.
    """
    if format == "csv":
        return _csv_response(session, name, raw)
    page = list(results.iter_rows(session, name, after_id=after, limit=limit))
    return ResultsPage(
        experiment=name,
        rows=tuple(
            StoredResult.model_validate(
                {
                    "unit": r.unit,
                    "replicate": r.replicate,
                    "measures": r.measures,
                    "covariates": r.covariates,
                    "producer": r.producer,
                }
            )
            for r in page
        ),
        next_after=page[-1].id if len(page) == limit else None,
    )


@router.get("/units", dependencies=[ReadRole])
def get_units(name: str, session: SessionDep) -> UnitTable:
    """The collapsed table of independent units (mean or pooled over replicates)."""
    return results.unit_table(session, name)


@router.get("/keys", dependencies=[ReadRole])
def get_keys(name: str, session: SessionDep) -> StoredKeys:
    """Every stored (unit, replicate): what a resuming producer skips."""
    _, spec = experiments.require(session, name)
    return StoredKeys(
        experiment=name,
        keys=tuple(
            StoredKey(unit=dict(zip(spec.unit_keys, unit, strict=True)), replicate=rep)
            for unit, rep in results.stored_keys(session, name)
        ),
    )
