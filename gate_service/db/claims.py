"""Claims (immutable, versioned specs) and their verdicts."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from ..hashing import sha256_text
from .engine import begin_write
from .models import ClaimRow, EntityRow, ExperimentRow, ResultRecord, VerdictRow


def latest(session: Session, name: str) -> ClaimRow | None:
    return session.scalars(
        select(ClaimRow).where(ClaimRow.name == name).order_by(ClaimRow.version.desc()).limit(1)
    ).one_or_none()


def latest_versions(session: Session) -> list[ClaimRow]:
    newest = (
        select(ClaimRow.name, func.max(ClaimRow.version).label("version"))
        .group_by(ClaimRow.name)
        .subquery()
    )
    return list(
        session.scalars(
            select(ClaimRow)
            .join(newest, (ClaimRow.name == newest.c.name) & (ClaimRow.version == newest.c.version))
            .order_by(ClaimRow.name)
        )
    )


def latest_verdict(session: Session, claim_id: int) -> VerdictRow | None:
    return session.scalars(
        select(VerdictRow)
        .where(VerdictRow.claim_id == claim_id)
        .order_by(VerdictRow.id.desc())
        .limit(1)
    ).one_or_none()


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
    session: Session,
    *,
    name: str,
    kind: str,
    experiment: str,
    spec_json: str,
    spec_hash: str,
    preregistered: bool,
    now: datetime,
) -> ClaimRow:
    """Add the next version of a claim (the caller decided it differs from the latest)."""
    begin_write(session)
    current = latest(session, name)
    row = ClaimRow(
        name=name,
        version=(current.version + 1) if current else 1,
        kind=kind,
        experiment=experiment,
        spec=spec_json,
        spec_hash=spec_hash,
        preregistered=preregistered,
        created_at=now,
    )
    session.add(row)
    session.flush()
    return row


def add_verdict(
    session: Session, claim: ClaimRow, body: str, data_hash: str, state: str, now: datetime
) -> VerdictRow:
    row = VerdictRow(
        claim_id=claim.id, body=body, data_hash=data_hash, data_state=state, evaluated_at=now
    )
    session.add(row)
    session.flush()
    return row
