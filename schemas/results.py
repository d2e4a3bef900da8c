"""Result rows and batches (DESIGN §4).

The models only; checking rows against their experiment and turning them into the
stored canonical form is the service's ingestion engine, ``gate_service.ingest``.
"""

from __future__ import annotations

from typing import Annotated, Any

from annotated_types import Ge, Le
from pydantic import ConfigDict, Field, StrictBool, StrictFloat, StrictInt, StringConstraints

from ._base import Name, NoNul, WireModel

MAX_BATCH_ROWS = 10_000

KeyValue = Annotated[str, StringConstraints(min_length=1, max_length=256), NoNul]
MeasureValue = StrictInt | StrictFloat
CategoryValue = Annotated[str, StringConstraints(max_length=256), NoNul]
CovariateValue = StrictBool | StrictInt | StrictFloat | CategoryValue

#: What a value of each declared measure type is (``ExperimentSpec.measures``): the
#: bounds the ingest checks a row against, written here once; the ingest's compiled
#: decoder is generated from them (``gate_service.ingest.wire_types``). A real must also
#: be finite, which JSON cannot break but by a literal too large for a float.
MEASURE_VALUES: dict[str, Any] = {
    "count": Annotated[StrictInt, Ge(0)],
    "proportion": Annotated[MeasureValue, Ge(0.0), Le(1.0)],
    "real": MeasureValue,
}
#: A count measure that holds the trials of a proportion: positive.
TRIALS_VALUE: Any = Annotated[StrictInt, Ge(1)]
#: What a value of each declared covariate type is (``ExperimentSpec.covariates``).
COVARIATE_VALUES: dict[str, Any] = {
    "bool": StrictBool,
    "category": CategoryValue,
    "real": MeasureValue,
}


class ProducerInfo(WireModel):
    """Who made a row: producer name, its version, and the run that made it."""

    name: Name = Field(description="the producer's name, e.g. embodiment")
    version: Annotated[str, StringConstraints(min_length=1, max_length=64), NoNul] = Field(
        description="the producer's version, e.g. 0.1.0"
    )
    run_id: Annotated[str, StringConstraints(min_length=1, max_length=128), NoNul] = Field(
        description="the run that made the row (one per gate produce invocation)"
    )


class ResultRow(WireModel):
    """One (independent unit, replicate) observation."""

    unit: dict[Name, KeyValue] = Field(
        description="unit key -> value, exactly the experiment's unit keys"
    )
    replicate: StrictInt | KeyValue | None = Field(
        default=None,
        description="the replicate (e.g. the seed); present if and only if the experiment "
        "declares a replicate_key",
    )
    measures: dict[Name, MeasureValue] = Field(
        description="measure name -> value, exactly the declared measures: a proportion in "
        "[0, 1], a count a non-negative integer, a real finite"
    )
    covariates: dict[Name, CovariateValue] = Field(
        default_factory=dict,
        description="covariate name -> value (real, bool or category text), the same for "
        "every replicate of the unit",
    )
    producer: ProducerInfo | None = Field(
        default=None, description="who made the row (the producer runner stamps it)"
    )


class ResultBatch(WireModel):
    """Up to 10,000 rows that land in one transaction, all or none."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "rows": [
                        {
                            "unit": {"source": "ur5e", "target": "panda"},
                            "replicate": 0,
                            "measures": {
                                "success_transfer": 0.42,
                                "success_scratch": 0.38,
                                "transfer_gain": 0.04,
                                "n_eval": 50,
                            },
                            "covariates": {"distance": 1.7, "class_match": True},
                            "producer": {"name": "embodiment", "version": "0.1.0", "run_id": "r1"},
                        }
                    ]
                }
            ]
        }
    )

    rows: tuple[ResultRow, ...] = Field(
        min_length=1,
        max_length=MAX_BATCH_ROWS,
        description="1 to 10,000 rows of the experiment named in the path",
    )


class IngestResponse(WireModel):
    """What a batch did: rows stored, and rows equal to ones already stored."""

    inserted: int = Field(description="rows stored by this batch")
    duplicates: int = Field(
        description="rows equal to stored ones (or repeated within the batch): not stored "
        "again, not an error, so a retried batch is safe"
    )
