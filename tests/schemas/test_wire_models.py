"""The wire models alone: strictness and the per-experiment row validator."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from pydantic import ValidationError

from schemas import ExperimentSpec, ResultBatch, ResultRow, validate_batch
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


def test_validator_reports_every_problem_with_its_location() -> None:
    bad = row()
    bad["measures"]["success_transfer"] = 1.2
    bad["measures"]["n_eval"] = 3.0
    del bad["covariates"]["distance"]
    bad.pop("replicate")
    rows = ResultBatch.model_validate({"rows": [row(), bad]}).rows
    _, errors = validate_batch(SPEC, rows)
    assert sorted(e.loc for e in errors) == sorted(
        [
            ("rows", 1, "replicate"),
            ("rows", 1, "measures", "success_transfer"),
            ("rows", 1, "measures", "n_eval"),
            ("rows", 1, "covariates", "distance"),
        ]
    )


def test_canonical_rows_are_typed_and_sorted() -> None:
    rows = ResultBatch.model_validate({"rows": [row(distance=2)]}).rows
    canonical, errors = validate_batch(SPEC, rows)
    assert errors == []
    assert canonical[0].unit_key == '["ur5e","panda"]'
    assert canonical[0].replicate == "i:0"
    assert json.loads(canonical[0].covariates) == {"class_match": True, "distance": 2.0}
    assert canonical[0].covariates == '{"class_match":true,"distance":2.0}'


def test_int_and_string_replicates_stay_distinct() -> None:
    a = validate_batch(SPEC, ResultBatch.model_validate({"rows": [row(seed=0)]}).rows)[0][0]
    b = validate_batch(SPEC, ResultBatch.model_validate({"rows": [row(seed="0")]}).rows)[0][0]
    assert a.replicate != b.replicate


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
