"""Simulated datasets as the evaluators see them: ClaimData built from rows in memory."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from typing import Any

from gate_service.claims import ClaimData, RawRow
from gate_service.units import collapse
from schemas import ClaimEnvelope, ClaimSpec, ExperimentSpec

Row = tuple[Mapping[str, str], int | str | None, Mapping[str, Any], Mapping[str, Any]]


def claim_spec(**fields: Any) -> ClaimSpec:
    """A validated claim spec from keyword fields (``name`` defaults to ``"calibration"``)."""
    fields.setdefault("name", "calibration")
    spec: ClaimSpec = ClaimEnvelope.model_validate({"claim": fields}).claim
    return spec


def claim_data(
    experiment: ExperimentSpec,
    rows: Iterable[Row],
    entities: Mapping[str, Mapping[str, Mapping[str, Any]]] | None = None,
) -> ClaimData:
    """ClaimData from (unit, replicate, measures, covariates) rows, collapsed like the store."""
    raw = [RawRow(dict(u), r, dict(m), dict(c)) for u, r, m, c in rows]
    records = [
        (
            json.dumps([row.unit[k] for k in experiment.unit_keys]),
            "" if row.replicate is None else str(row.replicate),
            json.dumps(dict(row.measures)),
            json.dumps(dict(row.covariates)),
        )
        for row in raw
    ]
    return ClaimData(
        experiment=experiment,
        table=collapse(experiment, records),
        rows=raw,
        entities=entities or {},
    )
