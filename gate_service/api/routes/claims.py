from __future__ import annotations

from dataclasses import asdict
from typing import Any

from fastapi import APIRouter, Response
from starlette.concurrency import run_in_threadpool

from schemas import ClaimSpec, Verdict

from ... import verdicts
from ..deps import AdminRole, DatabaseDep, ReadRole

router = APIRouter(tags=["claims"])


@router.post("/claims", dependencies=[AdminRole], response_model=None)
async def post_claim(
    spec: ClaimSpec, database: DatabaseDep, response: Response
) -> Verdict | dict[str, Any]:
    """Register a claim (a new version if the spec changed) and evaluate it, returning the
    Verdict; with ``preregister: true`` only register it (before any data exist)."""
    outcome = await run_in_threadpool(verdicts.submit, database, spec)
    if isinstance(outcome, verdicts.Registration):
        response.status_code = 201
        return asdict(outcome)
    return outcome


@router.get("/claims", dependencies=[ReadRole])
def list_claims(database: DatabaseDep) -> list[dict[str, Any]]:
    return verdicts.list_claims(database)


@router.get("/claims/{name}", dependencies=[ReadRole])
def get_claim(name: str, database: DatabaseDep) -> dict[str, Any]:
    return verdicts.get_claim(database, name)


@router.post("/claims/{name}/evaluate", dependencies=[AdminRole])
async def evaluate(name: str, database: DatabaseDep) -> Verdict:
    """Re-evaluate the latest version on the current data (same data: the stored verdict)."""
    return await run_in_threadpool(verdicts.evaluate, database, name)


@router.get("/verdicts", dependencies=[ReadRole])
def dashboard(database: DatabaseDep) -> dict[str, Any]:
    """The dashboard JSON: the latest verdict of every claim and a summary."""
    return verdicts.dashboard(database)
