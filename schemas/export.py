"""Write the JSON Schemas of the wire models, for producers in other languages."""

from __future__ import annotations

import json
from pathlib import Path

from pydantic import BaseModel, TypeAdapter

from . import ClaimSpec, Entity, ExperimentSpec, ResultBatch, ResultRow, Verdict
from .entities import EntityAttributes
from .results import IngestResponse
from .units import UnitTable

MODELS: dict[str, type[BaseModel]] = {
    "ExperimentSpec": ExperimentSpec,
    "Entity": Entity,
    "EntityAttributes": EntityAttributes,
    "ResultRow": ResultRow,
    "ResultBatch": ResultBatch,
    "IngestResponse": IngestResponse,
    "UnitTable": UnitTable,
    "Verdict": Verdict,
}


def export_schemas(directory: Path) -> list[Path]:
    """Write one ``<Model>.schema.json`` per wire model; returns the paths written."""
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    schemas = {name: model.model_json_schema() for name, model in MODELS.items()}
    schemas["ClaimSpec"] = TypeAdapter(ClaimSpec).json_schema()
    for name, schema in sorted(schemas.items()):
        path = directory / f"{name}.schema.json"
        path.write_text(json.dumps(schema, indent=2, sort_keys=True) + "\n")
        written.append(path)
    return written
