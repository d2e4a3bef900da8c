"""``/claims`` and ``/verdicts``: thin routes over the claim service.

An evaluating route (``POST /claims``, ``POST /claims/{name}/evaluate``) takes a place
in the evaluation pool before anything else (503 with Retry-After when there is none),
then runs in one of the pool's own few threads (`evaluating.in_pool`), never in the
threads that serve reads, and waits for one without holding a thread or a database
connection: a queue of heavy claims cannot hold up ``/healthz`` or a GET.
"""

from __future__ import annotations

from typing import Annotated, Any

import anyio.to_thread
from fastapi import APIRouter, Body, Depends, Header, Query, Request, Response

from schemas import ClaimInfo, ClaimSpec, Dashboard, Registration, Verdict
from schemas.responses import ErrorDetail
from schemas.verdicts import VerdictName

from ...errors import Invalid
from ...verdicts import board, refusals, service
from ..deps import AdminRole, DatabaseDep, ReadRole
from ..errors_doc import errors
from ..evaluating import in_pool, loop_limiter
from ..examples import CLAIM_EXAMPLES

router = APIRouter(tags=["claims"], responses=errors(401, 403, 404, 409, 413, 422))


_BUSY: dict[int | str, dict[str, Any]] = {
    503: {
        "model": ErrorDetail,
        "description": "Every evaluation worker is busy and the queue is full "
        "(GATE_CLAIM_WORKERS, GATE_CLAIM_QUEUE); the Retry-After header says when to retry",
        "content": {
            "application/json": {
                "example": {
                    "detail": "the gate is evaluating 2 claims and 64 more are waiting "
                    "(GATE_CLAIM_WORKERS, GATE_CLAIM_QUEUE); retry in 5 s"
                }
            }
        },
    }
}

#: Threads that check the token of an evaluating route; the rest of a burst waits for one
#: without holding a thread of the shared pool that /healthz and reads run in.
AUTH_THREADS = 2
_AUTH = -1  # the auth limiter's key among a loop's limiters


async def _admin(
    request: Request,
    database: DatabaseDep,
    authorization: Annotated[str | None, Header()] = None,
) -> None:
    """`AdminRole`'s own check, in this router's few threads: 45 claims posted at once would
    otherwise take 45 of the shared threads (and connections) for their token checks."""
    limiter = loop_limiter(_AUTH, AUTH_THREADS)
    check = AdminRole.dependency
    assert check is not None
    await anyio.to_thread.run_sync(check, request, database, authorization, limiter=limiter)


AdminInPool = Depends(_admin)


def _exact(body: Verdict | Registration, status_code: int = 200) -> Response:
    # One serialiser for every route, so the same verdict is the same bytes everywhere.
    return Response(body.model_dump_json(), status_code=status_code, media_type="application/json")


@router.post(
    "/claims",
    dependencies=[AdminInPool],
    response_model=Verdict,
    responses={
        201: {
            "model": Registration,
            "description": "preregister: true: the claim is stored, not evaluated",
        },
        **_BUSY,
    },
)
async def post_claim(
    spec: Annotated[ClaimSpec, Body(openapi_examples=CLAIM_EXAMPLES)],
    database: DatabaseDep,
    request: Request,
) -> Response:
    """Register a claim (a new version if the spec changed) and evaluate it, returning the
    Verdict; with ``preregister: true`` only register it (201, before any data exist).

    A claim whose estimated cost exceeds the time limit is refused (422, with the
    estimate); one stopped at the limit is ``inconclusive`` saying so, and not stored as
    a verdict. A refusal stores no claim; its spec and reason are kept for the claim's
    page."""
    try:
        outcome = await in_pool(request, lambda pool: service.submit(database, spec, pool))
    except Invalid as exc:  # refused: the claim's page shows why (`refusals`)
        await anyio.to_thread.run_sync(refusals.record, database, spec, exc.detail)
        raise
    if isinstance(outcome, Registration):
        return _exact(outcome, status_code=201)
    return _exact(outcome)


@router.get("/claims", dependencies=[ReadRole])
def list_claims(database: DatabaseDep) -> list[ClaimInfo]:
    """The latest version of every registered claim, by name."""
    return service.list_claims(database)


@router.get("/claims/{name}", dependencies=[ReadRole])
def get_claim(name: str, database: DatabaseDep) -> ClaimInfo:
    """The latest version of one claim, with its spec."""
    return service.get_claim(database, name)


@router.post(
    "/claims/{name}/evaluate", dependencies=[AdminInPool], response_model=Verdict, responses=_BUSY
)
async def evaluate(name: str, database: DatabaseDep, request: Request) -> Response:
    """Re-evaluate the latest version on the current data (same data: the stored verdict)."""
    verdict = await in_pool(request, lambda pool: service.evaluate(database, name, pool))
    return _exact(verdict)


@router.get("/claims/{name}/verdicts", dependencies=[ReadRole])
def verdict_history(name: str, database: DatabaseDep) -> list[Verdict]:
    """Every stored evaluation of every version of the claim, newest first, each with its
    claim version, data hash and whether it is stale now."""
    return board.history(database, name)


@router.get("/verdicts", dependencies=[ReadRole], response_model=Dashboard)
def dashboard(
    database: DatabaseDep,
    experiment: Annotated[
        str | None, Query(description="only the claims on this experiment")
    ] = None,
    verdict: Annotated[VerdictName | None, Query(description="only this verdict")] = None,
    stale: Annotated[
        bool | None, Query(description="only stale (true) or only current (false) verdicts")
    ] = None,
) -> Response:
    """The dashboard JSON: the latest verdict of every claim that matches the filters, and
    a summary that counts those (an unknown query parameter is 422)."""
    shown = board.dashboard(database, experiment=experiment, verdict=verdict, stale=stale)
    # serialised once by its own model: validating a thousand verdicts again as the
    # response model would cost more than reading them
    return Response(shown.model_dump_json(), media_type="application/json")
