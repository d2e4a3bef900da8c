from __future__ import annotations

from fastapi import APIRouter, Path, Response

from schemas import NAME_PATTERN, EntityAttributes, EntityInfo

from ...db import entities
from ..deps import ProducerRole, ReadRole, SessionDep

router = APIRouter(prefix="/entities", tags=["entities"])

NamePath = Path(pattern=NAME_PATTERN)


@router.put("/{kind}/{name}", dependencies=[ProducerRole])
def upsert(
    body: EntityAttributes,
    session: SessionDep,
    response: Response,
    kind: str = NamePath,
    name: str = NamePath,
    force: bool = False,
) -> EntityInfo:
    """Create (201) or update an entity; changing one that results reference needs ?force=true."""
    info, outcome = entities.upsert(session, kind, name, body.attributes, force=force)
    response.status_code = 201 if outcome == "created" else 200
    return info


@router.get("/{kind}", dependencies=[ReadRole])
def list_kind(session: SessionDep, kind: str = NamePath) -> list[EntityInfo]:
    return entities.list_kind(session, kind)
