"""A whole batch: the fast path where it can, the reference path for located errors."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from operator import itemgetter
from typing import Any

from pydantic import ValidationError

from schemas import ExperimentSpec, ResultBatch
from schemas.jsonbody import json_body_errors

from .canonical import CanonicalRow, ProducerKey, RowError, validate_batch
from .fast_path import decoder_for


@dataclass(frozen=True)
class PreparedBatch:
    """A batch that passed every check: canonical rows and each row's producer."""

    rows: list[CanonicalRow]
    producers: list[ProducerKey]

    @cached_property
    def units_distinct(self) -> bool:
        """Whether every row names another unit (the usual batch): then no two rows share
        a key, nor a unit whose covariates could disagree. Computed once, asked by the
        covariate check here and the store's in-batch duplicate check."""
        return len(set(map(itemgetter(0), self.rows))) == len(self.rows)


class BatchRejected(ValueError):
    """A batch that fails the wire model or its experiment; ``errors`` are located details."""

    def __init__(self, errors: list[dict[str, Any]], *, too_many_rows: bool = False) -> None:
        super().__init__(f"{len(errors)} error(s) in the batch")
        self.errors = errors
        self.too_many_rows = too_many_rows


def _covariate_agreement(batch: PreparedBatch) -> list[RowError]:
    if batch.units_distinct:
        return []
    # as many distinct (unit, covariates) pairs as distinct units: every unit agrees
    rows = batch.rows
    if len(set(map(itemgetter(0, 3), rows))) == len(set(map(itemgetter(0), rows))):
        return []
    errors = []
    first: dict[str, tuple[int, str]] = {}
    for index, row in enumerate(rows):
        seen = first.setdefault(row.unit_key, (index, row.covariates))
        if seen[1] != row.covariates:
            errors.append(
                RowError(
                    ("rows", index, "covariates"),
                    f"covariates differ from row {seen[0]} of the same unit {row.unit}; "
                    "covariates are unit-level facts and must agree across replicates",
                    "covariate_mismatch",
                )
            )
    return errors


def _fast(spec: ExperimentSpec, body: bytes | str) -> PreparedBatch | None:
    done = decoder_for(spec).decode(body)
    return None if done is None else PreparedBatch(*done)


def _body_errors(errors: Sequence[RowError]) -> list[dict[str, Any]]:
    return [{**e.as_detail(), "loc": ["body", *e.loc]} for e in errors]


def prepare_batch(spec: ExperimentSpec, body: bytes | str | ResultBatch) -> PreparedBatch:
    """Check a raw JSON batch (or a parsed one) against the wire model and its experiment.

    Raises ``BatchRejected`` with every located error; nothing about the batch is partial.
    """
    prepared = None if isinstance(body, ResultBatch) else _fast(spec, body)
    if prepared is None:
        if isinstance(body, ResultBatch):
            batch = body
        else:
            # what the models cannot see (lone surrogates, integers beyond 64 bits, depth),
            # located: the service's body guard leaves POST /results to this check
            # (``gate_service.api.limits.SELF_GUARDED``), so it must run before any parse
            guarded = json_body_errors(body)
            if guarded:
                raise BatchRejected(guarded)
            try:
                batch = ResultBatch.model_validate_json(body)
            except ValidationError as exc:
                details = exc.errors(include_url=False, include_context=False, include_input=False)
                too_many = any(e["type"] == "too_long" and e["loc"] == ("rows",) for e in details)
                raise BatchRejected(
                    [{**e, "loc": ["body", *e["loc"]]} for e in details], too_many_rows=too_many
                ) from exc
        canonical, errors = validate_batch(spec, batch.rows)
        if errors:
            raise BatchRejected(_body_errors(errors))
        producers: list[ProducerKey] = [
            None if r.producer is None else (r.producer.name, r.producer.version, r.producer.run_id)
            for r in batch.rows
        ]
        prepared = PreparedBatch(canonical, producers)
    errors = _covariate_agreement(prepared)
    if errors:
        raise BatchRejected(_body_errors(errors))
    return prepared
