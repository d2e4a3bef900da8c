from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path, Response

from schemas import NAME_PATTERN, EntityAttributes, EntityInfo

from ...db import entities
from ..deps import ProducerRole, ReadRole, SessionDep
from ..errors_doc import errors

router = APIRouter(prefix="/entities", tags=["entities"], responses=errors(401, 403, 422))

# Annotated, so each parameter gets its own Path(): one shared FieldInfo confuses FastAPI.
NamePath = Annotated[str, Path(pattern=NAME_PATTERN)]


@router.put(
    "/{kind}/{name}",
    dependencies=[ProducerRole],
    responses={
        201: {"model": EntityInfo, "description": "the entity was created"},
        **errors(
            409,
            413,
            notes={
                409: "Stored results name this entity and its attributes would change: retry "
                "with ?force=true to change them anyway (verdicts that used it become stale)"
            },
        ),
    },
)
def upsert(
    kind: NamePath,
    name: NamePath,
    body: EntityAttributes,
    session: SessionDep,
    response: Response,
    force: bool = False,
) -> EntityInfo:
    """Create (201) or update an entity; changing one that results reference needs ?force=true."""
    info, outcome = entities.upsert(session, kind, name, body.attributes, force=force)
    response.status_code = 201 if outcome == "created" else 200
    return info


@router.get("/{kind}", dependencies=[ReadRole])
def list_kind(kind: NamePath, session: SessionDep) -> list[EntityInfo]:
    return entities.list_kind(session, kind)
