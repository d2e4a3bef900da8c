"""The wire models alone: strictness of specs, rows and batches, and the JSON Schemas."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from pydantic import ValidationError

from schemas import ExperimentSpec, ResultBatch, ResultRow
from schemas.export import export_schemas
from tests.utils.factories import PAIRWISE, row

SPEC = ExperimentSpec.model_validate(PAIRWISE)


def _error(spec: dict[str, object]) -> str:
    with pytest.raises(ValidationError) as info:
        ExperimentSpec.model_validate(spec)
    return str(info.value)


def test_spec_rules() -> None:
    assert "replicate_key" in _error({**PAIRWISE, "replicate_key": "source"})
    assert "distinct" in _error({**PAIRWISE, "unit_keys": ["a", "a"]})
    assert "only a proportion" in _error(
        {**PAIRWISE, "measures": {"n": {"type": "count", "trials": "n"}}}
    )
    assert "must name a count" in _error(
        {
            **PAIRWISE,
            "measures": {"p": {"type": "proportion", "trials": "q"}, "q": {"type": "real"}},
        }
    )
    assert "not unit keys" in _error({**PAIRWISE, "entities": {"robot": "morphology"}})
    assert "used twice" in _error({**PAIRWISE, "covariates": {"n_eval": "real"}})
    assert "extra" in _error({**PAIRWISE, "colour": "red"}).lower()
    assert "pattern" in _error({**PAIRWISE, "name": "UPPER"})


def test_trials_measures() -> None:
    assert SPEC.trials_measures() == {"n_eval"}


def test_row_is_strict() -> None:
    with pytest.raises(ValidationError):
        ResultRow.model_validate({**row(), "measures": {"n_eval": "50"}})
    with pytest.raises(ValidationError):
        ResultRow.model_validate({**row(), "unit": {"source": 1}})
    with pytest.raises(ValidationError):
        ResultBatch.model_validate({"rows": [row()], "extra": True})


def test_export_writes_loadable_json_schemas(tmp_path: Path) -> None:
    paths = export_schemas(tmp_path)
    names = {p.name for p in paths}
    assert {
        "ExperimentSpec.schema.json",
        "ResultBatch.schema.json",
        "ClaimSpec.schema.json",
    } <= names
    batch = json.loads((tmp_path / "ResultBatch.schema.json").read_text())
    assert batch["additionalProperties"] is False
    assert batch["properties"]["rows"]["maxItems"] == 10_000
