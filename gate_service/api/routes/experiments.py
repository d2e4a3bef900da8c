from __future__ import annotations

from fastapi import APIRouter, Response

from schemas import ExperimentInfo, ExperimentSpec

from ...db import experiments
from ..deps import AdminRole, ReadRole, SessionDep
from ..errors_doc import errors

router = APIRouter(prefix="/experiments", tags=["experiments"], responses=errors(401, 403, 422))


@router.post(
    "",
    dependencies=[AdminRole],
    status_code=201,
    responses={
        200: {"model": ExperimentInfo, "description": "the identical spec was already registered"},
        **errors(
            409,
            413,
            notes={
                409: "The name is registered with a different spec: register it under a new name"
            },
        ),
    },
)
def register(spec: ExperimentSpec, session: SessionDep, response: Response) -> ExperimentInfo:
    """Register an experiment; re-registering the identical spec is a no-op (200)."""
    info, created = experiments.register(session, spec)
    response.status_code = 201 if created else 200
    return info


@router.get("", dependencies=[ReadRole])
def list_experiments(session: SessionDep) -> list[ExperimentInfo]:
    return experiments.list_all(session)


@router.get("/{name}", dependencies=[ReadRole], responses=errors(404))
def get(name: str, session: SessionDep) -> ExperimentInfo:
    return experiments.get(session, name)
