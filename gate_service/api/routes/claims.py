from __future__ import annotations

from dataclasses import asdict
from typing import Any

from fastapi import APIRouter, Response
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

from schemas import ClaimSpec, Verdict

from ... import verdicts
from ..deps import AdminRole, DatabaseDep, ReadRole

router = APIRouter(tags=["claims"])


def _exact(verdict: Verdict) -> Response:
    # One serialiser for every route, so the same verdict is the same bytes everywhere.
    return Response(verdict.model_dump_json(), media_type="application/json")


@router.post("/claims", dependencies=[AdminRole], response_model=Verdict)
async def post_claim(spec: ClaimSpec, database: DatabaseDep) -> Response | JSONResponse:
    """Register a claim (a new version if the spec changed) and evaluate it, returning the
    Verdict; with ``preregister: true`` only register it (201, before any data exist)."""
    outcome = await run_in_threadpool(verdicts.submit, database, spec)
    if isinstance(outcome, verdicts.Registration):
        return JSONResponse(asdict(outcome), status_code=201)
    return _exact(outcome)


@router.get("/claims", dependencies=[ReadRole])
def list_claims(database: DatabaseDep) -> list[dict[str, Any]]:
    return verdicts.list_claims(database)


@router.get("/claims/{name}", dependencies=[ReadRole])
def get_claim(name: str, database: DatabaseDep) -> dict[str, Any]:
    return verdicts.get_claim(database, name)


@router.post("/claims/{name}/evaluate", dependencies=[AdminRole], response_model=Verdict)
async def evaluate(name: str, database: DatabaseDep) -> Response:
    """Re-evaluate the latest version on the current data (same data: the stored verdict)."""
    return _exact(await run_in_threadpool(verdicts.evaluate, database, name))


@router.get("/verdicts", dependencies=[ReadRole])
def dashboard(database: DatabaseDep) -> dict[str, Any]:
    """The dashboard JSON: the latest verdict of every claim and a summary."""
    return verdicts.dashboard(database)
