"""Result rows and batches (DESIGN §4).

The models only; checking rows against their experiment and turning them into the
stored canonical form is the service's ingestion engine, ``gate_service.ingest``.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, StrictBool, StrictFloat, StrictInt, StringConstraints

from ._base import Name, WireModel

MAX_BATCH_ROWS = 10_000

KeyValue = Annotated[str, StringConstraints(min_length=1, max_length=256)]
MeasureValue = StrictInt | StrictFloat
CovariateValue = (
    StrictBool | StrictInt | StrictFloat | Annotated[str, StringConstraints(max_length=256)]
)


class ProducerInfo(WireModel):
    """Who made a row: producer name, its version, and the run that made it."""

    name: Name
    version: Annotated[str, StringConstraints(min_length=1, max_length=64)]
    run_id: Annotated[str, StringConstraints(min_length=1, max_length=128)]


class ResultRow(WireModel):
    """One (independent unit, replicate) observation."""

    unit: dict[Name, KeyValue]
    replicate: StrictInt | KeyValue | None = None
    measures: dict[Name, MeasureValue]
    covariates: dict[Name, CovariateValue] = Field(default_factory=dict)
    producer: ProducerInfo | None = None


class ResultBatch(WireModel):
    """Up to 10,000 rows that land in one transaction, all or none."""

    rows: tuple[ResultRow, ...] = Field(min_length=1, max_length=MAX_BATCH_ROWS)


class IngestResponse(WireModel):
    inserted: int
    duplicates: int
