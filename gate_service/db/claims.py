"""Claims (immutable, versioned specs) and their verdicts.

Every function returns domain objects (`StoredClaim`, `StoredVerdict`, wire
models), never ORM rows: the claim service above never sees SQLAlchemy.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime

from pydantic import TypeAdapter
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from schemas import ClaimSpec, ExperimentSpec

from ..hashing import sha256_text
from . import experiments
from .engine import begin_write
from .models import ClaimRow, EntityRow, ExperimentRow, ResultRecord, VerdictRow

_SPEC: TypeAdapter[ClaimSpec] = TypeAdapter(ClaimSpec)


@dataclass(frozen=True)
class StoredClaim:
    """One stored version of a claim.

    Attributes:
        id: the store's key of this version (what its verdicts refer to).
        spec: the spec as stored (validated when read).
        spec_hash: the claim's content hash (without ``preregister``).
        created_at: when this version was stored (UTC).
    """

    id: int
    name: str
    version: int
    kind: str
    experiment: str
    spec: ClaimSpec
    spec_hash: str
    preregistered: bool
    created_at: datetime


@dataclass(frozen=True)
class StoredVerdict:
    """One evaluation of a claim version.

    Attributes:
        body: the Verdict's JSON exactly as it was first served.
        data_hash: the hash of the unit table it used.
        data_state: `data_state` at evaluation time; a different current
            state makes the verdict stale.
    """

    id: int
    claim_id: int
    body: str
    data_hash: str
    data_state: str
    evaluated_at: datetime


def _utc(moment: datetime) -> datetime:
    # SQLite hands back naive datetimes; only UTC is ever stored
    return moment if moment.tzinfo is not None else moment.replace(tzinfo=UTC)


def _claim(row: ClaimRow) -> StoredClaim:
    return StoredClaim(
        id=row.id,
        name=row.name,
        version=row.version,
        kind=row.kind,
        experiment=row.experiment,
        spec=_SPEC.validate_json(row.spec),
        spec_hash=row.spec_hash,
        preregistered=row.preregistered,
        created_at=_utc(row.created_at),
    )


def _verdict(row: VerdictRow) -> StoredVerdict:
    return StoredVerdict(
        id=row.id,
        claim_id=row.claim_id,
        body=row.body,
        data_hash=row.data_hash,
        data_state=row.data_state,
        evaluated_at=_utc(row.evaluated_at),
    )


def experiment_spec(session: Session, name: str) -> ExperimentSpec:
    """The registered spec of a claim's experiment; NotFound if there is none."""
    _, spec = experiments.require(session, name)
    return spec


def _latest_row(session: Session, name: str) -> ClaimRow | None:
    return session.scalars(
        select(ClaimRow).where(ClaimRow.name == name).order_by(ClaimRow.version.desc()).limit(1)
    ).one_or_none()


def latest(session: Session, name: str) -> StoredClaim | None:
    """The latest version of the claim `name`, or None."""
    row = _latest_row(session, name)
    return None if row is None else _claim(row)


def latest_versions(session: Session) -> list[StoredClaim]:
    """The latest version of every claim, by name."""
    newest = (
        select(ClaimRow.name, func.max(ClaimRow.version).label("version"))
        .group_by(ClaimRow.name)
        .subquery()
    )
    rows = session.scalars(
        select(ClaimRow)
        .join(newest, (ClaimRow.name == newest.c.name) & (ClaimRow.version == newest.c.version))
        .order_by(ClaimRow.name)
    )
    return [_claim(row) for row in rows]


def latest_verdict(session: Session, claim_id: int) -> StoredVerdict | None:
    """The newest verdict of one claim version, or None."""
    row = session.scalars(
        select(VerdictRow)
        .where(VerdictRow.claim_id == claim_id)
        .order_by(VerdictRow.id.desc())
        .limit(1)
    ).one_or_none()
    return None if row is None else _verdict(row)


def data_state(session: Session, experiment: str, entity_kinds: set[str]) -> str:
    """What a verdict depends on besides its spec: the experiment's rows (append-only, so
    their count changes exactly when they change) and the versions of the entities."""
    n_rows = session.scalar(
        select(func.count())
        .select_from(ResultRecord)
        .join(ExperimentRow, ExperimentRow.id == ResultRecord.experiment_id)
        .where(ExperimentRow.name == experiment)
    )
    versions = session.execute(
        select(EntityRow.kind, EntityRow.name, EntityRow.version)
        .where(EntityRow.kind.in_(sorted(entity_kinds)))
        .order_by(EntityRow.kind, EntityRow.name)
    ).all()
    digest = sha256_text(";".join(f"{k}/{n}@{v}" for k, n, v in versions))
    return f"rows={n_rows};entities={digest}"


def store(
    session: Session, spec: ClaimSpec, *, spec_hash: str, preregistered: bool, now: datetime
) -> StoredClaim:
    """Add the next version of a claim (the caller decided it differs from the latest)."""
    begin_write(session)
    current = _latest_row(session, spec.name)
    row = ClaimRow(
        name=spec.name,
        version=(current.version + 1) if current else 1,
        kind=spec.kind,
        experiment=spec.experiment,
        spec=spec.model_dump_json(),
        spec_hash=spec_hash,
        preregistered=preregistered,
        created_at=now,
    )
    session.add(row)
    session.flush()
    return _claim(row)


def add_verdict(
    session: Session, claim_id: int, body: str, data_hash: str, state: str, now: datetime
) -> StoredVerdict:
    """Store one evaluation of the claim version `claim_id`."""
    row = VerdictRow(
        claim_id=claim_id, body=body, data_hash=data_hash, data_state=state, evaluated_at=now
    )
    session.add(row)
    session.flush()
    return _verdict(row)


def verdict_history(session: Session, name: str) -> list[tuple[StoredClaim, StoredVerdict]]:
    """Every stored evaluation of every version of the claim `name`, newest first.

    Each verdict comes with the claim version it evaluated; empty when the claim has
    no verdict (or does not exist: the caller tells the two apart).
    """
    rows = session.execute(
        select(ClaimRow, VerdictRow)
        .join(VerdictRow, VerdictRow.claim_id == ClaimRow.id)
        .where(ClaimRow.name == name)
        .order_by(VerdictRow.id.desc())
    ).all()
    return [(_claim(claim), _verdict(verdict)) for claim, verdict in rows]
