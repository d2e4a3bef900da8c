from __future__ import annotations

import csv
import io
from collections.abc import Iterator
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Query, Request
from fastapi.responses import StreamingResponse
from starlette.concurrency import run_in_threadpool

from schemas import MAX_BATCH_ROWS, IngestResponse, ResultBatch, UnitTable
from schemas.responses import ResultsPage, StoredKey, StoredKeys, StoredResult

from ...db import experiments, results
from ..deps import ProducerRole, ReadRole, SessionDep
from ..docs import raw_json_body
from ..errors_doc import errors
from ..query import Cursor

router = APIRouter(
    prefix="/experiments/{name}",
    tags=["results"],
    responses=errors(
        401, 403, 404, 422, notes={404: "The experiment named in the path is not registered"}
    ),
)


@router.post(
    "/results",
    dependencies=[ProducerRole],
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
async def post_results(name: str, request: Request, session: SessionDep) -> IngestResponse:
    """Ingest a batch (≤ 10,000 rows) in one transaction: all rows land or none.

    Identical re-posts count as duplicates; the same key with other values is 409.
    """
    # The raw bytes go to the store, which parses them once against the experiment.
    return await run_in_threadpool(results.ingest, session, name, await request.body())


def _csv_lines(session: SessionDep, name: str) -> Iterator[str]:
    _, spec = experiments.require(session, name)
    header: list[str] = list(spec.unit_keys)
    if spec.replicate_key:
        header.append(spec.replicate_key)
    header += list(spec.measures) + list(spec.covariates)
    header += ["producer_name", "producer_version", "run_id"]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in results.iter_rows(session, name):
        line: list[Any] = [row.unit[k] for k in spec.unit_keys]
        if spec.replicate_key:
            line.append(row.replicate)
        line += [row.measures[m] for m in spec.measures]
        line += [row.covariates.get(c) for c in spec.covariates]
        line += [row.producer["name"], row.producer["version"], row.producer["run_id"]]
        writer.writerow(line)
        if buffer.tell() > 64 * 1024:
            yield buffer.getvalue()
            buffer.seek(0)
            buffer.truncate()
    yield buffer.getvalue()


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
) -> ResultsPage | StreamingResponse:
    """Stored rows, paginated by cursor; ``?format=csv`` streams every row as CSV."""
    if format == "csv":
        experiments.require(session, name)  # 404 before the stream starts
        return StreamingResponse(
            _csv_lines(session, name),
            media_type="text/csv",
            headers={"content-disposition": f'attachment; filename="{name}.csv"'},
        )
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
