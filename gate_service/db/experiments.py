"""Experiments: register (idempotent), read, list, and the protocol that made their rows."""

from __future__ import annotations

from sqlalchemy import func, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from schemas import ExperimentInfo, ExperimentSpec
from schemas.experiments import ExperimentProtocol, ProtocolRecord

from ..errors import Conflict, NotFound
from ..hashing import content_hash
from .engine import begin_write
from .models import ExperimentRow, ResultRecord
from .store_util import iso, utcnow


def spec_hash(spec: ExperimentSpec) -> str:
    body = spec.model_dump(mode="json")
    if body.get("roles") is None:
        # specs registered before roles existed keep their hash (re-registering is a no-op)
        body.pop("roles", None)
    return content_hash(body)


def _row(session: Session, name: str) -> ExperimentRow | None:
    return session.scalars(select(ExperimentRow).where(ExperimentRow.name == name)).one_or_none()


def require(session: Session, name: str) -> tuple[ExperimentRow, ExperimentSpec]:
    row = _row(session, name)
    if row is None:
        raise NotFound(f"experiment {name!r} is not registered")
    return row, ExperimentSpec.model_validate_json(row.spec)


def _info(session: Session, row: ExperimentRow) -> ExperimentInfo:
    n_rows, n_units = session.execute(
        select(func.count(), func.count(func.distinct(ResultRecord.unit_key))).where(
            ResultRecord.experiment_id == row.id
        )
    ).one()
    return ExperimentInfo(
        spec=ExperimentSpec.model_validate_json(row.spec),
        spec_hash=row.spec_hash,
        created_at=iso(row.created_at),
        n_rows=n_rows,
        n_units=n_units,
        protocol=_protocol(row),
    )


def _protocol(row: ExperimentRow) -> ExperimentProtocol | None:
    return None if row.protocol is None else ExperimentProtocol.model_validate_json(row.protocol)


def register(session: Session, spec: ExperimentSpec) -> tuple[ExperimentInfo, bool]:
    """Store a new experiment; an identical re-registration is a no-op (created=False)."""
    digest = spec_hash(spec)
    begin_write(session)
    existing = _row(session, spec.name)
    if existing is None:
        row = ExperimentRow(
            name=spec.name,
            spec=spec.model_dump_json(),  # declared order kept; the hash is order-free
            spec_hash=digest,
            created_at=utcnow(),
        )
        session.add(row)
        try:
            session.flush()
        except IntegrityError:  # a concurrent registration won the race; compare with it
            session.rollback()
            return register(session, spec)
        info = _info(session, row)
        session.commit()
        return info, True
    if existing.spec_hash != digest:
        session.rollback()
        raise Conflict(
            f"experiment {spec.name!r} is already registered with a different spec; "
            "register the changed spec under a new name (e.g. a .v2 suffix)"
        )
    info = _info(session, existing)
    session.rollback()
    return info, False


def get(session: Session, name: str) -> ExperimentInfo:
    row, _ = require(session, name)
    return _info(session, row)


def list_all(session: Session) -> list[ExperimentInfo]:
    rows = session.scalars(select(ExperimentRow).order_by(ExperimentRow.name)).all()
    return [_info(session, row) for row in rows]


def record_protocol(session: Session, name: str, protocol: ExperimentProtocol) -> ProtocolRecord:
    """Record the protocol that makes ``name``'s rows, or confirm the one recorded.

    The first protocol is recorded while the experiment holds no rows; the same protocol
    (by hash) again is a no-op; another one is a ``Conflict``: the rows of two protocols
    never mix. Rows stored before any protocol was recorded (imported, or made before
    protocols were recorded) are of an unknown protocol, so a producer run is refused
    there too.
    """
    # the check and the write in one transaction, the row locked (FOR UPDATE on
    # PostgreSQL, BEGIN IMMEDIATE on SQLite): of two runs racing, the second sees the first
    begin_write(session)
    row = session.scalars(
        select(ExperimentRow).where(ExperimentRow.name == name).with_for_update()
    ).one_or_none()
    if row is None:
        session.rollback()
        raise NotFound(f"experiment {name!r} is not registered")
    recorded = _protocol(row)
    if recorded is not None:
        session.rollback()
        if recorded.hash == protocol.hash:
            return ProtocolRecord(experiment=name, protocol=recorded, recorded=False)
        raise Conflict(
            f"experiment {name!r} holds rows of another protocol: {recorded.producer} plan "
            f"{recorded.plan!r} ({recorded.hash[:19]}), not {protocol.producer} plan "
            f"{protocol.plan!r} ({protocol.hash[:19]}); rows of two protocols never mix: "
            "run this plan against its own experiments or another database"
        )
    n_rows = session.scalar(
        select(func.count()).select_from(ResultRecord).where(ResultRecord.experiment_id == row.id)
    )
    if n_rows:
        session.rollback()
        raise Conflict(
            f"experiment {name!r} holds {n_rows} rows whose protocol was never recorded "
            f"(imported, or made before protocols were recorded), so {protocol.producer} plan "
            f"{protocol.plan!r} cannot be known to match them: run it against its own "
            "experiments or another database"
        )
    row.protocol = protocol.model_dump_json()
    row.protocol_hash = protocol.hash
    session.commit()
    return ProtocolRecord(experiment=name, protocol=protocol, recorded=True)
