"""Result ingestion (one transaction per batch, safe retries) and reading rows back."""

from __future__ import annotations

import json
import uuid
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from sqlalchemy import select
from sqlalchemy.exc import IntegrityError, OperationalError
from sqlalchemy.orm import Session

from schemas import (
    CanonicalRow,
    ExperimentSpec,
    IngestResponse,
    ResultRow,
    UnitTable,
    replicate_value,
    validate_batch,
)

from ..errors import Conflict, Invalid
from ..units import collapse
from . import experiments
from .engine import begin_write
from .models import EntityRefRow, IngestBatchRow, ResultRecord
from .store_util import chunks, insert_ignoring_conflicts, utcnow

#: Bound parameters per IN (...) lookup; far below SQLite's and PostgreSQL's limits.
LOOKUP_CHUNK = 900
MAX_RACE_RETRIES = 5


@dataclass(frozen=True)
class StoredRow:
    """A result as stored: the wire fields plus its provenance."""

    unit: dict[str, str]
    replicate: int | str | None
    measures: dict[str, Any]
    covariates: dict[str, Any]
    producer: dict[str, str | None]
    id: int


def _describe(spec: ExperimentSpec, unit_key: str, replicate: str) -> dict[str, Any]:
    values = json.loads(unit_key)
    key: dict[str, Any] = {"unit": dict(zip(spec.unit_keys, values, strict=True))}
    if spec.replicate_key is not None:
        key["replicate"] = replicate_value(replicate)
    return key


def _in_batch_duplicates(
    spec: ExperimentSpec, rows: Sequence[CanonicalRow]
) -> tuple[list[CanonicalRow], int]:
    unique: dict[tuple[str, str], CanonicalRow] = {}
    duplicates = 0
    clashes = []
    for row in rows:
        key = (row.unit_key, row.replicate)
        first = unique.setdefault(key, row)
        if first is row:
            continue
        if (first.measures, first.covariates) == (row.measures, row.covariates):
            duplicates += 1
        else:
            clashes.append(_describe(spec, *key))
    if clashes:
        raise Conflict(
            {"message": "the batch holds the same key twice with different values; "
             "nothing was stored", "keys": clashes}
        )
    return list(unique.values()), duplicates


def _stored_for_units(
    session: Session, experiment_id: int, unit_keys: Sequence[str]
) -> list[tuple[str, str, str, str]]:
    found: list[tuple[str, str, str, str]] = []
    for part in chunks(sorted(set(unit_keys)), LOOKUP_CHUNK):
        found.extend(
            session.execute(
                select(
                    ResultRecord.unit_key,
                    ResultRecord.replicate,
                    ResultRecord.measures,
                    ResultRecord.covariates,
                ).where(ResultRecord.experiment_id == experiment_id, ResultRecord.unit_key.in_(part))
            )
        )
    return found


def _new_rows(
    session: Session, spec: ExperimentSpec, experiment_id: int, rows: Sequence[CanonicalRow]
) -> tuple[list[CanonicalRow], int]:
    """Split rows into new ones and duplicates of stored ones; 409 on any other overlap."""
    stored = _stored_for_units(session, experiment_id, [row.unit_key for row in rows])
    by_key = {(unit, rep): (measures, covariates) for unit, rep, measures, covariates in stored}
    covariates_of = {unit: covariates for unit, _, _, covariates in stored}
    new, duplicates, clashes, covariate_clashes = [], 0, [], []
    for row in rows:
        previous = by_key.get((row.unit_key, row.replicate))
        if previous is not None:
            if previous == (row.measures, row.covariates):
                duplicates += 1
            else:
                clashes.append(_describe(spec, row.unit_key, row.replicate))
            continue
        unit_covariates = covariates_of.get(row.unit_key)
        if unit_covariates is not None and unit_covariates != row.covariates:
            covariate_clashes.append(_describe(spec, row.unit_key, row.replicate))
        new.append(row)
    if clashes:
        raise Conflict(
            {"message": "rows with these keys are already stored with other values; "
             "nothing of the batch was stored", "keys": clashes}
        )
    if covariate_clashes:
        raise Conflict(
            {"message": "covariates differ from those stored for other replicates of the "
             "same unit; nothing of the batch was stored", "keys": covariate_clashes}
        )
    return new, duplicates


def _producer_groups(batch_rows: Sequence[ResultRow]) -> dict[tuple[str | None, ...], list[int]]:
    groups: dict[tuple[str | None, ...], list[int]] = {}
    for index, row in enumerate(batch_rows):
        p = row.producer
        key = (None, None, None) if p is None else (p.name, p.version, p.run_id)
        groups.setdefault(key, []).append(index)
    return groups


def _write(
    session: Session,
    spec: ExperimentSpec,
    experiment_id: int,
    batch_rows: Sequence[ResultRow],
    canonical: Sequence[CanonicalRow],
    new: Sequence[CanonicalRow],
    duplicates: int,
) -> None:
    request_id = str(uuid.uuid4())
    now = utcnow()
    new_ids = {id(row) for row in new}
    records: list[dict[str, Any]] = []
    for (name, version, run_id), indices in _producer_groups(batch_rows).items():
        mine = [canonical[i] for i in indices if id(canonical[i]) in new_ids]
        batch = IngestBatchRow(
            experiment_id=experiment_id,
            request_id=request_id,
            producer_name=name,
            producer_version=version,
            run_id=run_id,
            n_rows=len(indices),
            inserted=len(mine),
            duplicates=len(indices) - len(mine),
            received_at=now,
        )
        session.add(batch)
        session.flush()
        records.extend(
            {
                "experiment_id": experiment_id,
                "unit_key": row.unit_key,
                "replicate": row.replicate,
                "measures": row.measures,
                "covariates": row.covariates,
                "batch_id": batch.id,
            }
            for row in mine
        )
    if records:
        session.execute(ResultRecord.__table__.insert(), records)
    refs = {
        (kind, row.unit[key]) for row in new for key, kind in spec.entities.items()
    }
    insert_ignoring_conflicts(
        session,
        EntityRefRow.__table__,  # type: ignore[arg-type]
        [{"experiment_id": experiment_id, "kind": k, "name": n} for k, n in sorted(refs)],
    )


def ingest(session: Session, experiment: str, batch_rows: Sequence[ResultRow]) -> IngestResponse:
    """Store a batch in one transaction: all rows land or none.

    Rows identical to stored ones (same key, same measures and covariates) are counted
    as duplicates, so a retried batch is safe. The same key with other values is a 409
    naming the keys. Canonical rows are built in the same order as ``batch_rows``.
    """
    for attempt in range(MAX_RACE_RETRIES):
        begin_write(session)
        try:
            row, spec = experiments.require(session, experiment)
            canonical, errors = validate_batch(spec, batch_rows)
            if errors:
                raise Invalid([{**e.as_detail(), "loc": ["body", *e.loc]} for e in errors])
            unique, in_batch = _in_batch_duplicates(spec, canonical)
            new, stored = _new_rows(session, spec, row.id, unique)
            # Keep ``canonical`` aligned with ``batch_rows`` for provenance grouping.
            _write(session, spec, row.id, batch_rows, canonical, new, in_batch + stored)
            session.commit()
            return IngestResponse(inserted=len(new), duplicates=in_batch + stored)
        except (IntegrityError, OperationalError) as exc:
            # A concurrent writer stored one of our keys between our read and our insert
            # (PostgreSQL), or a deadlock/serialisation failure; re-read and decide again.
            session.rollback()
            if attempt == MAX_RACE_RETRIES - 1 or (
                isinstance(exc, OperationalError) and "locked" in str(exc)
            ):
                raise
        except BaseException:
            session.rollback()
            raise
    raise AssertionError("unreachable")


def iter_rows(
    session: Session, experiment: str, *, after_id: int = 0, limit: int | None = None
) -> Iterator[StoredRow]:
    """Stored rows in insertion order, with their producer provenance."""
    row, spec = experiments.require(session, experiment)
    query = (
        select(
            ResultRecord.id,
            ResultRecord.unit_key,
            ResultRecord.replicate,
            ResultRecord.measures,
            ResultRecord.covariates,
            IngestBatchRow.producer_name,
            IngestBatchRow.producer_version,
            IngestBatchRow.run_id,
        )
        .join(IngestBatchRow, IngestBatchRow.id == ResultRecord.batch_id)
        .where(ResultRecord.experiment_id == row.id, ResultRecord.id > after_id)
        .order_by(ResultRecord.id)
    )
    if limit is not None:
        query = query.limit(limit)
    for rid, unit_key, rep, measures, covariates, p_name, p_version, run_id in session.execute(
        query
    ):
        yield StoredRow(
            unit=dict(zip(spec.unit_keys, json.loads(unit_key), strict=True)),
            replicate=replicate_value(rep),
            measures=json.loads(measures),
            covariates=json.loads(covariates),
            producer={"name": p_name, "version": p_version, "run_id": run_id},
            id=rid,
        )


def stored_keys(session: Session, experiment: str) -> list[tuple[list[str], int | str | None]]:
    """Every stored (unit key values, replicate), for producers that resume."""
    row, _ = experiments.require(session, experiment)
    found = session.execute(
        select(ResultRecord.unit_key, ResultRecord.replicate)
        .where(ResultRecord.experiment_id == row.id)
        .order_by(ResultRecord.unit_key, ResultRecord.replicate)
    )
    return [(json.loads(unit), replicate_value(rep)) for unit, rep in found]


def unit_table(session: Session, experiment: str) -> UnitTable:
    """The collapsed table of independent units the gate evaluates claims on."""
    row, spec = experiments.require(session, experiment)
    records = session.execute(
        select(
            ResultRecord.unit_key,
            ResultRecord.replicate,
            ResultRecord.measures,
            ResultRecord.covariates,
        )
        .where(ResultRecord.experiment_id == row.id)
        .order_by(ResultRecord.unit_key, ResultRecord.replicate)
    )
    return collapse(spec, records)
