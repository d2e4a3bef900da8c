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

from schemas import MAX_BATCH_ROWS, ExperimentSpec, IngestResponse, ResultBatch, UnitTable

from ..errors import Conflict, Invalid, TooLarge
from ..ingest import (
    BatchRejected,
    CanonicalRow,
    PreparedBatch,
    ProducerKey,
    prepare_batch,
    replicate_value,
)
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
            {
                "message": "the batch holds the same key twice with different values; "
                "nothing was stored",
                "keys": clashes,
            }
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
                ).where(
                    ResultRecord.experiment_id == experiment_id, ResultRecord.unit_key.in_(part)
                )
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
            {
                "message": "rows with these keys are already stored with other values; "
                "nothing of the batch was stored",
                "keys": clashes,
            }
        )
    if covariate_clashes:
        raise Conflict(
            {
                "message": "covariates differ from those stored for other replicates of the "
                "same unit; nothing of the batch was stored",
                "keys": covariate_clashes,
            }
        )
    return new, duplicates


def _write(
    session: Session,
    spec: ExperimentSpec,
    experiment_id: int,
    batch: PreparedBatch,
    new: Sequence[CanonicalRow],
) -> None:
    """One provenance record per distinct producer in the batch, then the new rows."""
    request_id = str(uuid.uuid4())
    now = utcnow()
    new_ids = {id(row) for row in new}
    groups: dict[ProducerKey, list[CanonicalRow]] = {}
    for row, producer in zip(batch.rows, batch.producers, strict=True):
        groups.setdefault(producer, []).append(row)
    records: list[tuple[Any, ...]] = []
    for producer, rows in groups.items():
        mine = [row for row in rows if id(row) in new_ids]
        name, version, run_id = producer if producer is not None else (None, None, None)
        record = IngestBatchRow(
            experiment_id=experiment_id,
            request_id=request_id,
            producer_name=name,
            producer_version=version,
            run_id=run_id,
            n_rows=len(rows),
            inserted=len(mine),
            duplicates=len(rows) - len(mine),
            received_at=now,
        )
        session.add(record)
        session.flush()
        records.extend(
            (experiment_id, r.unit_key, r.replicate, r.measures, r.covariates, record.id)
            for r in mine
        )
    _insert_many(session, records)
    refs = {(kind, row.unit[key]) for row in new for key, kind in spec.entities.items()}
    insert_ignoring_conflicts(
        session,
        EntityRefRow.__table__,  # type: ignore[arg-type]
        [{"experiment_id": experiment_id, "kind": k, "name": n} for k, n in sorted(refs)],
    )


_INSERT_COLUMNS = "experiment_id, unit_key, replicate, measures, covariates, batch_id"


def _insert_many(session: Session, records: list[tuple[Any, ...]]) -> None:
    """A plain DBAPI executemany: the ORM/Core layer costs more than the insert itself here."""
    if not records:
        return
    connection = session.connection()
    marker = "?" if connection.dialect.paramstyle == "qmark" else "%s"
    sql = f"INSERT INTO results ({_INSERT_COLUMNS}) VALUES ({', '.join([marker] * 6)})"
    connection.exec_driver_sql(sql, records)


def ingest(
    session: Session, experiment: str, body: bytes | str | ResultBatch, *, dry_run: bool = False
) -> IngestResponse:
    """Store a batch in one transaction: all rows land or none (``dry_run``: none, always).

    ``body`` is the raw JSON of a ResultBatch (or a parsed one). Rows identical to stored
    ones (same key, same measures and covariates) count as duplicates, so a retried batch
    is safe; the same key with other values is a 409 naming the keys.
    """
    for attempt in range(MAX_RACE_RETRIES):
        begin_write(session)
        try:
            row, spec = experiments.require(session, experiment)
            try:
                batch = prepare_batch(spec, body)
            except BatchRejected as exc:
                if exc.too_many_rows:
                    raise TooLarge(
                        f"a batch holds at most {MAX_BATCH_ROWS} rows; split it"
                    ) from exc
                raise Invalid(exc.errors) from exc
            unique, in_batch = _in_batch_duplicates(spec, batch.rows)
            new, stored = _new_rows(session, spec, row.id, unique)
            _write(session, spec, row.id, batch, new)
            if dry_run:  # every check ran, the insert included; keep nothing
                session.rollback()
            else:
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
