"""Claims (immutable, versioned specs) and their verdicts.

Every function returns domain objects (`StoredClaim`, `StoredVerdict`, wire
models), never ORM rows: the claim service above never sees SQLAlchemy.
"""

from __future__ import annotations

import json
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from functools import lru_cache

from pydantic import TypeAdapter
from sqlalchemy import func, select
from sqlalchemy.orm import Session, aliased

from schemas import ClaimSpec, ExperimentSpec

from ..hashing import sha256_text
from . import experiments
from .engine import begin_write
from .models import (
    ClaimRefusalRow,
    ClaimRow,
    EntityRefRow,
    EntityRow,
    ExperimentRow,
    ResultRecord,
    VerdictRow,
)
from .store_util import chunks

#: Bound parameters per IN (...) lookup; far below SQLite's and PostgreSQL's limits.
LOOKUP_CHUNK = 900

_SPEC: TypeAdapter[ClaimSpec] = TypeAdapter(ClaimSpec)


@lru_cache(maxsize=4096)
def parse_spec(text: str) -> ClaimSpec:
    """A stored spec, parsed once per process (keyed by its text: stored specs never
    change, and the parsed spec is frozen)."""
    return _SPEC.validate_json(text)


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
        spec=parse_spec(row.spec),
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


def _experiment_ids(session: Session, names: Collection[str]) -> dict[str, int]:
    found: dict[str, int] = {}
    for part in chunks(sorted(set(names)), LOOKUP_CHUNK):
        rows = session.execute(
            select(ExperimentRow.name, ExperimentRow.id).where(ExperimentRow.name.in_(part))
        )
        found.update((name, experiment_id) for name, experiment_id in rows)
    return found


def data_states(session: Session, names: Collection[str]) -> dict[str, str]:
    """`data_state` of each named experiment, in three queries whatever the store holds."""
    ids = _experiment_ids(session, names)
    by_id = {experiment_id: name for name, experiment_id in ids.items()}
    counts: dict[int, int] = {}
    versions: dict[int, list[str]] = {experiment_id: [] for experiment_id in by_id}
    for part in chunks(sorted(by_id), LOOKUP_CHUNK):
        counted = session.execute(
            select(ResultRecord.experiment_id, func.count())
            .where(ResultRecord.experiment_id.in_(part))
            .group_by(ResultRecord.experiment_id)
        )
        counts.update((experiment_id, n) for experiment_id, n in counted)
        named = session.execute(
            select(EntityRefRow.experiment_id, EntityRow.kind, EntityRow.name, EntityRow.version)
            .join(
                EntityRow,
                (EntityRow.kind == EntityRefRow.kind) & (EntityRow.name == EntityRefRow.name),
            )
            .where(EntityRefRow.experiment_id.in_(part))
            .order_by(EntityRefRow.experiment_id, EntityRow.kind, EntityRow.name)
        )
        for experiment_id, kind, name, version in named:
            versions[experiment_id].append(f"{kind}/{name}@{version}")
    return {
        name: state_text(counts.get(experiment_id, 0), versions[experiment_id])
        for experiment_id, name in by_id.items()
    }


def state_text(n_rows: int, entity_versions: Sequence[str]) -> str:
    """The state string of an experiment with `n_rows` rows whose rows name the entities
    `entity_versions` (``kind/name@version``, sorted by kind and name)."""
    return f"rows={n_rows};refs={sha256_text(';'.join(entity_versions))}"


def data_state(session: Session, experiment: str) -> str:
    """What a verdict depends on besides its spec: the experiment's rows (append-only, so
    their count changes exactly when they change) and the versions of the entities its
    rows name (`entity_refs`). Entities no row of it names are not read: changing one
    leaves its verdicts current, and a store of many other entities costs nothing here."""
    states = data_states(session, [experiment])
    if experiment not in states:
        experiments.require(session, experiment)  # NotFound
    return states[experiment]


def experiment_entities(
    session: Session, experiment: str, kinds: Collection[str]
) -> dict[str, dict[str, dict[str, object]]]:
    """kind -> name -> attributes of the entities the experiment's rows name (every kind in
    `kinds` present, possibly empty): what its claims can read, and nothing else."""
    out: dict[str, dict[str, dict[str, object]]] = {kind: {} for kind in sorted(kinds)}
    experiment_id = _experiment_ids(session, [experiment]).get(experiment)
    if experiment_id is None:
        experiments.require(session, experiment)  # NotFound
    # driven from entity_refs' primary key (experiment_id, kind, name): a seek per entity
    rows = session.execute(
        select(EntityRow.kind, EntityRow.name, EntityRow.attributes)
        .select_from(EntityRefRow)
        .join(
            EntityRow,
            (EntityRow.kind == EntityRefRow.kind) & (EntityRow.name == EntityRefRow.name),
        )
        .where(EntityRefRow.experiment_id == experiment_id)
        .order_by(EntityRefRow.kind, EntityRefRow.name)
    )
    for kind, name, attributes in rows:
        if kind in out:
            out[kind][name] = json.loads(attributes)
    return out


def latest_with_verdicts(
    session: Session,
    *,
    family: str | None = None,
    experiment: str | None = None,
    names: Collection[str] | None = None,
) -> list[tuple[StoredClaim, StoredVerdict | None]]:
    """The latest version of every claim, by name, each with its newest verdict (or None),
    in one query. With `family`, only the claims of that family; with `experiment`, only
    the claims on that experiment; with `names`, only the claims of those names."""
    newer = aliased(ClaimRow)
    # correlated through the indexes on claims.name and verdicts.claim_id, so that a
    # filter (experiment, family) reads only the claims it keeps
    newest = select(func.max(newer.version)).where(newer.name == ClaimRow.name).scalar_subquery()
    last = (
        select(func.max(VerdictRow.id))
        .where(VerdictRow.claim_id == ClaimRow.id)
        .correlate(ClaimRow)
        .scalar_subquery()
    )
    claim_columns = [getattr(ClaimRow, c) for c in _CLAIM_COLUMNS]
    verdict_columns = [getattr(VerdictRow, c) for c in _VERDICT_COLUMNS]
    # columns, not ORM objects: a thousand rows through the identity map cost more than
    # the query
    query = (
        select(*claim_columns, *verdict_columns)
        .select_from(ClaimRow)
        .outerjoin(VerdictRow, VerdictRow.id == last)
        .where(ClaimRow.version == newest)
        .order_by(ClaimRow.name)
    )
    if experiment is not None:
        query = query.where(ClaimRow.experiment == experiment)
    if names is not None:
        query = query.where(ClaimRow.name.in_(sorted(names)))
    if family is not None:
        # a prefilter on the stored JSON (a superset: names cannot hold a quote); the
        # parsed spec decides
        query = query.where(ClaimRow.spec.contains(f'"family":"{family}"', autoescape=True))
    out: list[tuple[StoredClaim, StoredVerdict | None]] = []
    width = len(_CLAIM_COLUMNS)
    for row in session.execute(query):
        fields = dict(zip(_CLAIM_COLUMNS, row[:width], strict=True))
        claim = StoredClaim(
            **{
                **fields,
                "spec": parse_spec(fields["spec"]),
                "created_at": _utc(fields["created_at"]),
            }
        )
        if family is not None and claim.spec.family != family:
            continue
        values = dict(zip(_VERDICT_COLUMNS, row[width:], strict=True))
        verdict = (
            None
            if values["id"] is None
            else StoredVerdict(**{**values, "evaluated_at": _utc(values["evaluated_at"])})
        )
        out.append((claim, verdict))
    return out


_CLAIM_COLUMNS = (
    "id",
    "name",
    "version",
    "kind",
    "experiment",
    "spec",
    "spec_hash",
    "preregistered",
    "created_at",
)
_VERDICT_COLUMNS = ("id", "claim_id", "body", "data_hash", "data_state", "evaluated_at")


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


@dataclass(frozen=True)
class StoredRefusal:
    """The latest refused post of a claim name.

    Attributes:
        spec: the posted spec (it parsed: only a valid spec is refused by the gate).
        reason: the refusal, as the 422 said it.
        refused_at: when (UTC).
    """

    name: str
    experiment: str
    spec: ClaimSpec
    reason: str
    refused_at: datetime


def _refusal(row: ClaimRefusalRow) -> StoredRefusal:
    return StoredRefusal(
        name=row.name,
        experiment=row.experiment,
        spec=parse_spec(row.spec),
        reason=row.reason,
        refused_at=_utc(row.refused_at),
    )


def record_refusal(session: Session, spec: ClaimSpec, reason: str, now: datetime) -> None:
    """Keep `spec`'s refusal as its name's latest (the caller commits)."""
    begin_write(session)
    body = spec.model_dump_json(exclude_none=True)
    row = session.scalars(select(ClaimRefusalRow).where(ClaimRefusalRow.name == spec.name)).first()
    if row is None:
        session.add(
            ClaimRefusalRow(
                name=spec.name, experiment=spec.experiment, spec=body, reason=reason,
                refused_at=now,
            )
        )
        return
    row.experiment, row.spec, row.reason, row.refused_at = spec.experiment, body, reason, now


def refusal(session: Session, name: str) -> StoredRefusal | None:
    """The latest refusal of claim `name`, or None."""
    row = session.scalars(select(ClaimRefusalRow).where(ClaimRefusalRow.name == name)).first()
    return None if row is None else _refusal(row)


def refusals(session: Session) -> list[StoredRefusal]:
    """The latest refusal of every claim name, by name."""
    rows = session.scalars(select(ClaimRefusalRow).order_by(ClaimRefusalRow.name))
    return [_refusal(row) for row in rows]
