"""Entities: upsert with the rule that referenced entities change only when forced."""

from __future__ import annotations

import json

from sqlalchemy import select
from sqlalchemy.orm import Session

from schemas import EntityInfo, canonical_json

from ..errors import Conflict, Invalid
from .engine import begin_write
from .models import EntityRefRow, EntityRow, ExperimentRow
from .store_util import iso, utcnow


def _info(row: EntityRow) -> EntityInfo:
    return EntityInfo(
        kind=row.kind,
        name=row.name,
        attributes=json.loads(row.attributes),
        version=row.version,
        updated_at=iso(row.updated_at),
    )


def referencing_experiments(session: Session, kind: str, name: str) -> list[str]:
    return list(
        session.scalars(
            select(ExperimentRow.name)
            .join(EntityRefRow, EntityRefRow.experiment_id == ExperimentRow.id)
            .where(EntityRefRow.kind == kind, EntityRefRow.name == name)
            .order_by(ExperimentRow.name)
        )
    )


def upsert(
    session: Session, kind: str, name: str, attributes: dict[str, object], *, force: bool = False
) -> tuple[EntityInfo, str]:
    """Create or update an entity. Returns the entity and 'created' | 'updated' | 'unchanged'.

    Changing the attributes of an entity that stored results name is a 409 unless ``force``;
    the version then increases, which marks verdicts that used the old attributes stale.
    """
    try:
        text = canonical_json(attributes)
    except ValueError as exc:
        raise Invalid(
            [{"loc": ["body", "attributes"], "msg": str(exc), "type": "value_error"}]
        ) from exc
    begin_write(session)
    row = session.scalars(
        select(EntityRow).where(EntityRow.kind == kind, EntityRow.name == name)
    ).one_or_none()
    if row is None:
        row = EntityRow(kind=kind, name=name, attributes=text, version=1, updated_at=utcnow())
        session.add(row)
        session.commit()
        return _info(row), "created"
    if row.attributes == text:
        session.rollback()
        return _info(row), "unchanged"
    users = referencing_experiments(session, kind, name)
    if users and not force:
        session.rollback()
        raise Conflict(
            f"entity {kind}/{name} is referenced by results of {users}; changing its "
            "attributes would change what those results mean. Retry with ?force=true "
            "to change it anyway (verdicts that used it become stale)"
        )
    row.attributes = text
    row.version += 1
    row.updated_at = utcnow()
    session.commit()
    return _info(row), "updated"


def list_kind(session: Session, kind: str) -> list[EntityInfo]:
    rows = session.scalars(select(EntityRow).where(EntityRow.kind == kind).order_by(EntityRow.name))
    return [_info(row) for row in rows]


def attributes_by_name(session: Session, kind: str) -> dict[str, dict[str, object]]:
    return {info.name: info.attributes for info in list_kind(session, kind)}
