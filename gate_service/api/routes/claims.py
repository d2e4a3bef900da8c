"""``/claims`` and ``/verdicts``: thin routes over the claim service."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Body, Query, Response
from starlette.concurrency import run_in_threadpool

from schemas import ClaimInfo, ClaimSpec, Dashboard, Registration, Verdict
from schemas.verdicts import VerdictName

from ... import claim_history, claim_service
from ..deps import AdminRole, DatabaseDep, ReadRole
from ..errors_doc import errors
from ..examples import CLAIM_EXAMPLES

router = APIRouter(tags=["claims"], responses=errors(401, 403, 404, 409, 413, 422))


def _exact(body: Verdict | Registration, status_code: int = 200) -> Response:
    # One serialiser for every route, so the same verdict is the same bytes everywhere.
    return Response(body.model_dump_json(), status_code=status_code, media_type="application/json")


@router.post(
    "/claims",
    dependencies=[AdminRole],
    response_model=Verdict,
    responses={
        201: {
            "model": Registration,
            "description": "preregister: true: the claim is stored, not evaluated",
        }
    },
)
async def post_claim(
    spec: Annotated[ClaimSpec, Body(openapi_examples=CLAIM_EXAMPLES)], database: DatabaseDep
) -> Response:
    """Register a claim (a new version if the spec changed) and evaluate it, returning the
    Verdict; with ``preregister: true`` only register it (201, before any data exist)."""
    outcome = await run_in_threadpool(claim_service.submit, database, spec)
    if isinstance(outcome, Registration):
        return _exact(outcome, status_code=201)
    return _exact(outcome)


@router.get("/claims", dependencies=[ReadRole])
def list_claims(database: DatabaseDep) -> list[ClaimInfo]:
    """The latest version of every registered claim, by name."""
    return claim_service.list_claims(database)


@router.get("/claims/{name}", dependencies=[ReadRole])
def get_claim(name: str, database: DatabaseDep) -> ClaimInfo:
    """The latest version of one claim, with its spec."""
    return claim_service.get_claim(database, name)


@router.post("/claims/{name}/evaluate", dependencies=[AdminRole], response_model=Verdict)
async def evaluate(name: str, database: DatabaseDep) -> Response:
    """Re-evaluate the latest version on the current data (same data: the stored verdict)."""
    return _exact(await run_in_threadpool(claim_service.evaluate, database, name))


@router.get("/claims/{name}/verdicts", dependencies=[ReadRole])
def verdict_history(name: str, database: DatabaseDep) -> list[Verdict]:
    """Every stored evaluation of every version of the claim, newest first, each with its
    claim version, data hash and whether it is stale now."""
    return claim_history.history(database, name)


@router.get("/verdicts", dependencies=[ReadRole])
def dashboard(
    database: DatabaseDep,
    experiment: Annotated[
        str | None, Query(description="only the claims on this experiment")
    ] = None,
    verdict: Annotated[VerdictName | None, Query(description="only this verdict")] = None,
    stale: Annotated[
        bool | None, Query(description="only stale (true) or only current (false) verdicts")
    ] = None,
) -> Dashboard:
    """The dashboard JSON: the latest verdict of every claim that matches the filters, and
    a summary that counts those (an unknown query parameter is 422)."""
    return claim_history.dashboard(database, experiment=experiment, verdict=verdict, stale=stale)
