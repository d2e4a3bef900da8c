"""The reference path: every violation located, valid rows in their canonical text."""

from __future__ import annotations

import json

from gate_service.ingest import validate_batch
from schemas import ExperimentSpec, ResultBatch
from tests.utils.factories import PAIRWISE, row

SPEC = ExperimentSpec.model_validate(PAIRWISE)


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
