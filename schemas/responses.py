"""Bodies of the read routes that are not another wire model: the stored-results page,
the stored keys a resuming producer skips, and the health check."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import ConfigDict, Field

from ._base import WireModel


class StoredProducer(WireModel):
    """Who posted a stored row."""

    name: str | None = Field(description="the producer's name")
    version: str | None = Field(description="the producer's version")
    run_id: str | None = Field(description="the run that made the row")


class StoredResult(WireModel):
    """One stored (unit, replicate) row as ingested, with its provenance."""

    unit: dict[str, str] = Field(description="unit key -> value, in the experiment's key order")
    replicate: int | str | None = Field(
        description="the replicate (e.g. the seed); null where the experiment declares none"
    )
    measures: dict[str, int | float] = Field(description="measure name -> value")
    covariates: dict[str, Any] = Field(description="covariate name -> value")
    producer: StoredProducer = Field(description="the producer that posted the row")


class ResultsPage(WireModel):
    """``GET /experiments/{name}/results``: one page of stored rows, in insertion order."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "experiment": "embodiment.pairwise.v1",
                    "rows": [
                        {
                            "unit": {"source": "ur5e", "target": "panda"},
                            "replicate": 0,
                            "measures": {"success_transfer": 0.4, "n_eval": 20},
                            "covariates": {"distance": 1.7},
                            "producer": {"name": "embodiment", "version": "0.1.0", "run_id": "r1"},
                        }
                    ],
                    "next_after": None,
                }
            ]
        }
    )

    experiment: str = Field(description="the experiment")
    rows: tuple[StoredResult, ...] = Field(description="at most `limit` rows after the cursor")
    next_after: int | None = Field(
        description="the cursor of the next page (pass as ?after=); null on the last page"
    )


class StoredKey(WireModel):
    """One stored (unit, replicate)."""

    unit: dict[str, str] = Field(description="unit key -> value")
    replicate: int | str | None = Field(description="the replicate; null where none is declared")


class StoredKeys(WireModel):
    """``GET /experiments/{name}/keys``: every stored (unit, replicate), for resuming."""

    experiment: str = Field(description="the experiment")
    keys: tuple[StoredKey, ...] = Field(description="every stored key, sorted")


class Health(WireModel):
    """``GET /healthz``: liveness and database reachability."""

    status: Literal["ok"] = Field(
        description="ok whenever the service and its store answer (a store at fault is a "
        "503 whose detail says how)"
    )
    database: str = Field(description="the database dialect, sqlite or postgresql")
    schema_revision: str | None = Field(description="the migration the database is at")
    schema_current: bool = Field(description="the database is at the migrations' head")
    gate_version: str = Field(description="the gate's version")
    claim_time_limit_s: float | None = Field(
        default=None,
        description="the most seconds one claim's evaluation may take, reading its rows "
        "included (GATE_CLAIM_TIME_LIMIT_S); a client waits at least this long for a claim",
    )


class LocatedError(WireModel):
    """One failing input, located by its path (FastAPI/pydantic's validation-error item)."""

    # pydantic adds keys of its own (url, ctx, input); they are passed through as they are
    model_config = ConfigDict(extra="allow")

    loc: tuple[str | int, ...] = Field(
        description='where the input failed, e.g. ["body", "rows", 0, "measures", "n_eval"] '
        'or ["query", "limit"]'
    )
    msg: str = Field(description="what is wrong, in words")
    type: str = Field(description="the error's kind, e.g. missing, extra_forbidden, value_error")


class KeyConflict(WireModel):
    """A 409 of ingestion: the keys whose stored rows hold other values."""

    message: str = Field(description="what conflicted; nothing of the batch was stored")
    keys: tuple[dict[str, Any], ...] = Field(
        description="each conflicting key as {unit: {key: value}, replicate: ...}"
    )


class ErrorDetail(WireModel):
    """Every error answer: ``{"detail": ...}``, a message, the located input errors, or the
    conflicting keys of a batch."""

    detail: str | tuple[LocatedError, ...] | KeyConflict = Field(
        description="a one-line message; for invalid input, a list of located errors; for "
        "a batch whose keys are stored with other values, those keys"
    )
