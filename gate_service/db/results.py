"""Result ingestion (one transaction per batch, safe retries) and reading rows back.

The ingest's statements are written by hand, one path per dialect (SQLite: multi-row
VALUES on the sqlite3 connection; PostgreSQL: a batch as one JSON-array parameter): the
same statements through SQLAlchemy Core took 1.7x (SQLite) and 1.9x (PostgreSQL) the
store's time per batch (``benchmarks/ingest_sql.py``; docs/architecture.md has the figures).
"""

from __future__ import annotations

import json
import sqlite3
import uuid
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from functools import lru_cache
from itertools import chain, repeat
from operator import itemgetter
from typing import Any, TypeVar, cast

from sqlalchemy import Connection, Dialect, Table, select
from sqlalchemy.exc import DBAPIError, IntegrityError, OperationalError
from sqlalchemy.orm import Session

from schemas import (
    MAX_BATCH_ROWS,
    ExperimentSpec,
    IngestResponse,
    ResultBatch,
    UnitTable,
    decode_unit_key,
    unit_key_values,
)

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
from .models import IngestBatchRow, ResultRecord
from .store_util import utcnow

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
    key: dict[str, Any] = {"unit": decode_unit_key(unit_key, spec.unit_keys)}
    if spec.replicate_key is not None:
        key["replicate"] = replicate_value(replicate)
    return key


def _in_batch_duplicates(
    spec: ExperimentSpec, batch: PreparedBatch
) -> tuple[list[CanonicalRow], int]:
    rows = batch.rows
    # the usual batch: every unit once (no key tuples made), or every key once
    if batch.units_distinct or len(set(map(_KEY, rows))) == len(rows):
        return list(rows), 0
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
    """Stored (unit_key, replicate, measures, covariates) of these units.

    PostgreSQL: one query, the keys as one parameter, a JSON array (not a PostgreSQL
    array: psycopg writes arrays element by element in Python, json.dumps in C). SQLite:
    IN lists in the inserts' power-of-two chunks, each statement kept prepared (as fast
    as json_each without writing and parsing the JSON).
    """
    keys = list(set(unit_keys))  # the order of an IN list does not matter
    connection = session.connection()
    if connection.dialect.name == "postgresql":
        sql = (
            "SELECT unit_key, replicate, measures, covariates FROM results "
            "WHERE experiment_id = %s AND unit_key IN "
            "(SELECT json_array_elements_text(%s::json))"
        )
        found = connection.exec_driver_sql(sql, (experiment_id, json.dumps(keys)))
        return [tuple(r) for r in found]
    stored: list[tuple[str, str, str, str]] = []
    for chunk in _chunks(keys, _rows_per_statement(connection, 1, 1)):
        stored.extend(_sqlite_run(connection, _in_sql(len(chunk)), (experiment_id, *chunk)))
    return stored


@lru_cache(maxsize=16)
def _in_sql(size: int) -> str:
    marks = ",".join(f"?{i}" for i in range(2, size + 2))
    return (
        "SELECT unit_key, replicate, measures, covariates FROM results "
        f"WHERE experiment_id = ?1 AND unit_key IN ({marks})"
    )


def _new_rows(
    session: Session, spec: ExperimentSpec, experiment_id: int, rows: Sequence[CanonicalRow]
) -> tuple[list[CanonicalRow], int]:
    """Split rows into new ones and duplicates of stored ones; 409 on any other overlap."""
    stored = _stored_for_units(session, experiment_id, list(map(_UNIT_KEY, rows)))
    if not stored:  # none of these units has a stored row: all new, nothing to compare
        return list(rows), 0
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


_BATCHES = cast(Table, IngestBatchRow.__table__)


@lru_cache(maxsize=256)
def _parsed_spec(text: str) -> ExperimentSpec:
    """An experiment's spec from its stored JSON (parsed once per text; specs never change)."""
    return ExperimentSpec.model_validate_json(text)


def _mark(connection: Connection) -> str:
    """The DBAPI parameter placeholder for ``exec_driver_sql`` (psycopg ``%s``, sqlite3 ``?``)."""
    return "%s" if connection.dialect.name == "postgresql" else "?"


def _experiment(session: Session, name: str) -> tuple[int, ExperimentSpec]:
    """(id, spec) of a registered experiment, or NotFound as `experiments.require` says it.

    A plain DBAPI query, once per batch: the ORM select cost ten times the lookup.
    """
    connection = session.connection()
    found = connection.exec_driver_sql(
        f"SELECT id, spec FROM experiments WHERE name = {_mark(connection)}", (name,)
    ).first()
    if found is None:
        experiments.require(session, name)  # raises its NotFound
        raise AssertionError("unreachable")
    return found[0], _parsed_spec(found[1])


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
    if len(set(batch.producers)) == 1:  # the usual batch: one producer, no grouping
        groups = {batch.producers[0]: (batch.rows, new)}
    else:
        new_ids = set(map(id, new))
        by_producer: dict[ProducerKey, list[CanonicalRow]] = {}
        for row, producer in zip(batch.rows, batch.producers, strict=True):
            by_producer.setdefault(producer, []).append(row)
        groups = {
            producer: (rows, [row for row in rows if id(row) in new_ids])
            for producer, rows in by_producer.items()
        }
    for producer, (rows, mine) in groups.items():
        name, version, run_id = producer if producer is not None else (None, None, None)
        record = (experiment_id, request_id, name, version, run_id, len(rows), len(mine))
        record_id = _record_batch(session, (*record, len(rows) - len(mine), now))
        _insert_results(session, experiment_id, record_id, mine)
    units = list(map(_UNIT_VALUES, new))
    refs: list[tuple[str, str]] = []
    for kind, names in sorted(_entity_names(spec, units).items()):
        refs.extend(zip(repeat(kind), sorted(names)))
    _insert_refs(session, experiment_id, refs)


_RECORD_COLUMNS = (
    "experiment_id, request_id, producer_name, producer_version, run_id, n_rows, inserted, "
    "duplicates, received_at"
)


@lru_cache(maxsize=8)
def _received_at(dialect: Dialect) -> Callable[[Any], Any]:
    """How the ORM writes ``received_at`` on this dialect (SQLite: its DATETIME text)."""
    process = _BATCHES.c.received_at.type.bind_processor(dialect)
    return process if process is not None else (lambda value: value)


def _record_batch(session: Session, values: tuple[Any, ...]) -> int:
    """Insert one provenance record and return its id: a plain DBAPI statement (a Core
    insert cost more than the statement for one row), its timestamp written as the ORM
    writes it, so records read back alike whichever path stored them."""
    connection = session.connection()
    marks = ", ".join([_mark(connection)] * len(values))
    *head, received_at = values
    sql = f"INSERT INTO ingest_batches ({_RECORD_COLUMNS}) VALUES ({marks}) RETURNING id"
    found = connection.exec_driver_sql(
        sql, (*head, _received_at(connection.dialect)(received_at))
    )
    return int(found.scalar_one())


def _entity_names(spec: ExperimentSpec, units: list[tuple[str, ...]]) -> dict[str, set[str]]:
    """The entity names the units reference, per entity kind (one set per key: C-speed)."""
    names: dict[str, set[str]] = {}
    for key, kind in spec.entities.items():
        names.setdefault(kind, set()).update(map(itemgetter(spec.unit_keys.index(key)), units))
    return names


#: CanonicalRow fields by position, for C-speed ``map`` over a batch's rows
_UNIT_KEY = itemgetter(0)
_KEY = itemgetter(0, 1)  # (unit_key, replicate)
_STORED = itemgetter(0, 1, 2, 3)  # (unit_key, replicate, measures, covariates)
_UNIT_VALUES = itemgetter(4)


def _insert_results(
    session: Session, experiment_id: int, batch_id: int, rows: Sequence[CanonicalRow]
) -> None:
    """A plain DBAPI insert: the ORM/Core layer costs more than the insert itself here."""
    if not rows:
        return
    connection = session.connection()
    head = (
        "INSERT INTO results (experiment_id, batch_id, unit_key, replicate, measures, covariates) "
    )
    if connection.dialect.name == "postgresql":
        # one statement for the whole batch: the rows travel as one JSON array of arrays
        # (json.dumps escapes every non-ASCII character, which PostgreSQL's ->> restores);
        # the two ids are integers we made, never client text, so they are written in
        ids = f"{int(experiment_id)}, {int(batch_id)}"
        connection.exec_driver_sql(
            head + f"SELECT {ids}, r->>0, r->>1, r->>2, r->>3 FROM json_array_elements(%s::json) r",
            (json.dumps(list(map(_STORED, rows))),),
        )
    else:
        _sqlite_values(connection, head, (experiment_id, batch_id), list(map(_STORED, rows)))


def _insert_refs(session: Session, experiment_id: int, refs: list[tuple[str, str]]) -> None:
    """The experiment's (kind, name) entity references, stored ones skipped (as above)."""
    if not refs:
        return
    connection = session.connection()
    head = "INSERT INTO entity_refs (experiment_id, kind, name) "
    if connection.dialect.name == "postgresql":
        sql = f"SELECT {int(experiment_id)}, r->>0, r->>1 FROM json_array_elements(%s::json) r"
        connection.exec_driver_sql(head + sql + " ON CONFLICT DO NOTHING", (json.dumps(refs),))
    else:
        _sqlite_values(connection, head, (experiment_id,), refs, " ON CONFLICT DO NOTHING")


#: The most rows one SQLite statement inserts; a batch goes as full chunks of it, then one
#: chunk per binary digit of the rest (1,000 rows: 512 + 256 + 128 + 64 + 32 + 8), so a
#: table needs at most 10 statement texts, all kept prepared (``cached_statements``).
_CHUNK_ROWS = 512


def _chunk_sizes(n: int, top: int = _CHUNK_ROWS) -> list[int]:
    """Sizes summing to ``n``: full chunks of ``top`` (a power of two), then the rest's
    binary digits, largest first."""
    sizes = [top] * (n // top)
    rest, bit = n % top, top >> 1
    while rest:
        if rest & bit:
            sizes.append(bit)
            rest -= bit
        bit >>= 1
    return sizes


T = TypeVar("T")


def _chunks(items: Sequence[T], top: int) -> Iterator[Sequence[T]]:
    """Consecutive slices of ``items`` of the `_chunk_sizes` of their number."""
    start = 0
    for size in _chunk_sizes(len(items), top):
        yield items[start : start + size]
        start += size


def _rows_per_statement(connection: Connection, n_shared: int, width: int) -> int:
    """`_CHUNK_ROWS`, or the largest power of two below it whose parameters fit this
    SQLite's limit (999 before SQLite 3.32, 32,766 since)."""
    dbapi = connection.connection.dbapi_connection
    limit = dbapi.getlimit(sqlite3.SQLITE_LIMIT_VARIABLE_NUMBER)  # type: ignore[union-attr]
    most = max(1, min(_CHUNK_ROWS, (limit - n_shared) // width))
    return int(1 << (most.bit_length() - 1))


@lru_cache(maxsize=64)
def _values_sql(head: str, n_fixed: int, width: int, size: int, tail: str) -> str:
    """``head VALUES (...), (...) tail`` for ``size`` rows: the ``n_fixed`` values every row
    shares are ``?1``..``?n_fixed`` in each row (bound once), then ``width`` of its own."""
    shared = [f"?{i}" for i in range(1, n_fixed + 1)]
    rows = (
        "(" + ",".join(shared + [f"?{n_fixed + 1 + width * r + c}" for c in range(width)]) + ")"
        for r in range(size)
    )
    return head + "VALUES " + ",".join(rows) + tail


def _sqlite_values(
    connection: Connection,
    head: str,
    shared: tuple[Any, ...],
    rows: Sequence[tuple[Any, ...]],
    tail: str = "",
) -> None:
    """Insert ``rows`` with multi-row VALUES statements: per row, executemany's bind-step-
    reset round trip cost a third of the insert (one statement of 512 rows runs about 1.4×
    faster than executemany of them)."""
    width = len(rows[0])
    for chunk in _chunks(rows, _rows_per_statement(connection, len(shared), width)):
        sql = _values_sql(head, len(shared), width, len(chunk), tail)
        _sqlite_run(connection, sql, (*shared, *chain.from_iterable(chunk)))


def _sqlite_run(connection: Connection, sql: str, params: tuple[Any, ...]) -> list[Any]:
    """Run one of the ingest's bulk statements on the sqlite3 connection under
    ``connection``, in its open transaction, and return its rows.

    SQLAlchemy's execution context per statement (~13 us, ~20 statements a batch) cost
    more than binding a 512-row chunk; its errors are re-raised as SQLAlchemy's
    (IntegrityError, OperationalError), with the statement shortened and no parameters.
    """
    dbapi = connection.connection.dbapi_connection
    assert dbapi is not None
    try:
        return dbapi.execute(sql, params).fetchall()
    except sqlite3.Error as exc:
        shown = sql if len(sql) < 200 else f"{sql[:120]} ... ({len(params)} parameters)"
        raise DBAPIError.instance(shown, None, exc, sqlite3.Error, hide_parameters=True) from exc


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
            experiment_id, spec = _experiment(session, experiment)
            try:
                batch = prepare_batch(spec, body)
            except BatchRejected as exc:
                if exc.too_many_rows:
                    raise TooLarge(
                        f"a batch holds at most {MAX_BATCH_ROWS} rows; split it"
                    ) from exc
                raise Invalid(exc.errors) from exc
            unique, in_batch = _in_batch_duplicates(spec, batch)
            new, stored = _new_rows(session, spec, experiment_id, unique)
            _write(session, spec, experiment_id, batch, new)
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
            unit=decode_unit_key(unit_key, spec.unit_keys),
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
    return [(unit_key_values(unit), replicate_value(rep)) for unit, rep in found]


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
