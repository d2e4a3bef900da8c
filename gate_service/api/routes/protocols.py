"""The protocol that made an experiment's rows: recorded by the first producer run."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path, Response

from schemas import NAME_PATTERN
from schemas.experiments import ExperimentProtocol, ProtocolRecord

from ...db import experiments
from ..deps import ProducerRole, SessionDep
from ..errors_doc import errors

router = APIRouter(prefix="/experiments", tags=["experiments"], responses=errors(401, 403, 422))


@router.put(
    "/{name}/protocol",
    dependencies=[ProducerRole],
    responses={
        201: {"model": ProtocolRecord, "description": "the protocol was recorded"},
        **errors(
            404,
            409,
            413,
            notes={
                409: "The experiment holds rows of another protocol, or rows whose protocol "
                "was never recorded: run the plan against its own experiments"
            },
        ),
    },
)
def record(
    name: Annotated[str, Path(pattern=NAME_PATTERN)],
    protocol: ExperimentProtocol,
    session: SessionDep,
    response: Response,
) -> ProtocolRecord:
    """Record the protocol of an experiment that holds no rows yet (201), or confirm that
    a run's protocol is the recorded one (200); any other protocol is a 409."""
    answer = experiments.record_protocol(session, name, protocol)
    response.status_code = 201 if answer.recorded else 200
    return answer
