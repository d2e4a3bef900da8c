"""What the ingest fast path stores, byte for byte, and what it refuses.

The expected texts below were dumped from the code before the compiled (msgspec) fast
path replaced the per-row one (commit 7b66864, `prepare_batch` on the same batch): the
stored canonical JSON, and so every data hash, is unchanged by it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from gate_service.db import experiments, results
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.ingest import BatchRejected, prepare_batch, validate_batch
from gate_service.ingest.batch import _fast
from schemas import ExperimentSpec, ResultBatch
from tests.ingest.test_fast_path import SPEC
from tests.utils.factories import PAIRWISE, row

FIXED_ROWS: list[dict[str, Any]] = [
    {
        "unit": {"source": "ur5e", "target": "panda"},
        "replicate": 0,
        "measures": {
            "success_transfer": 0.42,
            "success_scratch": 0.38,
            "transfer_gain": 0.42 - 0.38,
            "n_eval": 50,
        },
        "covariates": {"distance": 1.7, "class_match": True, "source_class": "arm"},
        "producer": {"name": "embodiment", "version": "0.1.0", "run_id": "r1"},
    },
    {
        "unit": {"source": "go1", "target": "h1"},
        "replicate": 1,
        "measures": {
            "success_transfer": 1,
            "success_scratch": 0,
            "transfer_gain": 1e16,
            "n_eval": 20,
        },
        "covariates": {
            "distance": 12345678901234567890.0,
            "class_match": False,
            "source_class": "quadruped",
        },
        "producer": {"name": "embodiment", "version": "0.1.0", "run_id": "r1"},
    },
    {
        "unit": {"source": "a", "target": "b"},
        "replicate": 2,
        "measures": {
            "success_transfer": 1e-05,
            "success_scratch": 2.5e-07,
            "transfer_gain": -3,
            "n_eval": 7,
        },
        "covariates": {"distance": 7, "class_match": True, "source_class": 'q"uo\\te ü'},
        "producer": None,
    },
    {
        "unit": {"source": "x y", "target": "ü"},
        "replicate": "s-1",
        "measures": {
            "success_transfer": 0.1 + 0.2,
            "success_scratch": 0.0001,
            "transfer_gain": 123456789.125,
            "n_eval": 9007199254740993,
        },
        "covariates": {"distance": 1e-300, "class_match": False, "source_class": ""},
        "producer": {"name": "other", "version": "2", "run_id": "r2"},
    },
    {
        "unit": {"source": "t\tab", "target": "p"},
        "replicate": 3,
        "measures": {
            "success_transfer": 0.5,
            "success_scratch": 0.5,
            "transfer_gain": 1.7976931348623157e308,
            "n_eval": 1,
        },
        "covariates": {"distance": 5e-324, "class_match": True, "source_class": "arm"},
    },
]

#: (unit_key, replicate, measures, covariates) as the code before stored them
STORED_BEFORE = [
    (
        '["ur5e","panda"]',
        "i:0",
        '{"n_eval":50,"success_scratch":0.38,"success_transfer":0.42,'
        '"transfer_gain":0.03999999999999998}',
        '{"class_match":true,"distance":1.7,"source_class":"arm"}',
    ),
    (
        '["go1","h1"]',
        "i:1",
        '{"n_eval":20,"success_scratch":0.0,"success_transfer":1.0,"transfer_gain":1e+16}',
        '{"class_match":false,"distance":1.2345678901234567e+19,"source_class":"quadruped"}',
    ),
    (
        '["a","b"]',
        "i:2",
        '{"n_eval":7,"success_scratch":2.5e-07,"success_transfer":1e-05,"transfer_gain":-3.0}',
        '{"class_match":true,"distance":7.0,"source_class":"q\\"uo\\\\te \\u00fc"}',
    ),
    (
        '["x y","\\u00fc"]',
        "s:s-1",
        '{"n_eval":9007199254740993,"success_scratch":0.0001,'
        '"success_transfer":0.30000000000000004,"transfer_gain":123456789.125}',
        '{"class_match":false,"distance":1e-300,"source_class":""}',
    ),
    (
        '["t\\tab","p"]',
        "i:3",
        '{"n_eval":1,"success_scratch":0.5,"success_transfer":0.5,'
        '"transfer_gain":1.7976931348623157e+308}',
        '{"class_match":true,"distance":5e-324,"source_class":"arm"}',
    ),
]
PRODUCERS_BEFORE = [
    ("embodiment", "0.1.0", "r1"),
    ("embodiment", "0.1.0", "r1"),
    None,
    ("other", "2", "r2"),
    None,
]


def _stored(rows: Any) -> list[tuple[str, str, str, str]]:
    return [(r.unit_key, r.replicate, r.measures, r.covariates) for r in rows]


def _body(rows: list[dict[str, Any]]) -> bytes:
    return json.dumps({"rows": rows}).encode()


def test_the_fast_path_stores_what_the_code_before_stored() -> None:
    fast = _fast(SPEC, _body(FIXED_ROWS))
    assert fast is not None, "the fixed batch must take the fast path"
    assert _stored(fast.rows) == STORED_BEFORE
    assert fast.producers == PRODUCERS_BEFORE
    canonical, errors = validate_batch(SPEC, ResultBatch.model_validate({"rows": FIXED_ROWS}).rows)
    assert not errors
    assert list(fast.rows) == canonical  # the pydantic path, field by field


def test_each_row_alone_and_in_a_large_batch_is_stored_the_same() -> None:
    # one row per batch, and every row 400 times over (other batch-level branches)
    for index, single in enumerate(FIXED_ROWS):
        fast = _fast(SPEC, _body([single]))
        assert fast is not None and _stored(fast.rows) == [STORED_BEFORE[index]]
    many = [{**r, "replicate": f"r{i}"} for i in range(400) for r in FIXED_ROWS]
    fast = _fast(SPEC, _body(many))
    assert fast is not None
    expected = [(u, f"s:r{i}", m, c) for i in range(400) for (u, _, m, c) in STORED_BEFORE]
    assert _stored(fast.rows) == expected


def test_minus_zero_is_stored_as_zero_on_both_paths() -> None:
    minus = row(transfer=0.0, scratch=-0.0, distance=-0.0)
    minus["covariates"]["source_class"] = "arm"
    plus = row(transfer=0.0, scratch=0.0, distance=0.0)
    plus["covariates"]["source_class"] = "arm"
    fast_minus, fast_plus = _fast(SPEC, _body([minus])), _fast(SPEC, _body([plus]))
    assert fast_minus is not None and fast_plus is not None
    assert fast_minus.rows == fast_plus.rows
    assert "-0.0" not in fast_minus.rows[0].measures + fast_minus.rows[0].covariates
    reference, _ = validate_batch(SPEC, ResultBatch.model_validate({"rows": [minus]}).rows)
    assert reference == fast_plus.rows


def test_a_repost_with_minus_zero_is_a_duplicate_not_a_conflict(tmp_path: Path) -> None:
    database = Database(f"sqlite:///{tmp_path / 'gate.db'}")
    upgrade(database.engine)
    try:
        with database.session() as session:
            experiments.register(session, ExperimentSpec.model_validate(PAIRWISE))
            first = results.ingest(session, PAIRWISE["name"], _body([row(scratch=0.0)]))
            again = results.ingest(session, PAIRWISE["name"], _body([row(scratch=-0.0)]))
            assert (first.inserted, first.duplicates) == (1, 0)
            assert (again.inserted, again.duplicates) == (0, 1)
    finally:
        database.dispose()


def _rejected(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    body = _body(rows)
    assert _fast(SPEC, body) is None, "the fast path must not accept it"
    with pytest.raises(BatchRejected) as caught:
        prepare_batch(SPEC, body)
    return caught.value.errors


def _arm(r: dict[str, Any]) -> dict[str, Any]:
    r["covariates"]["source_class"] = "arm"
    return r


@pytest.mark.parametrize(
    ("path", "value"),
    [
        (("unit", "source"), "\ud800"),
        (("unit", "target"), "ab\udc00"),
        (("covariates", "source_class"), "\udfff"),
        (("replicate",), "\ud83d"),
        (("producer", "run_id"), "r\ud800"),
    ],
)
def test_a_lone_surrogate_is_refused_naming_its_field(path: tuple[str, ...], value: str) -> None:
    bad = _arm(row())
    node = bad
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    errors = _rejected([_arm(row(seed=5)), bad])
    assert [e["loc"] for e in errors] == [["body", "rows", 1, *path]]
    json.dumps(errors).encode("utf-8")  # the answer itself is encodable


def test_a_lone_surrogate_in_a_key_is_refused_with_the_key_escaped() -> None:
    bad = _arm(row())
    bad["unit"]["\ud800"] = "x"
    errors = _rejected([bad])
    assert ["body", "rows", 0, "unit", "\\ud800"] in [e["loc"] for e in errors]


@pytest.mark.parametrize(
    ("path", "value"),
    [
        (("measures", "transfer_gain"), 10**400),
        (("measures", "transfer_gain"), -(10**30)),
        (("measures", "success_transfer"), 2**64),
        (("covariates", "distance"), 10**400),
        (("measures", "n_eval"), 2**64),
        (("replicate",), 10**25),
    ],
)
def test_an_integer_too_large_is_refused_naming_its_field(
    path: tuple[str, ...], value: int
) -> None:
    bad = _arm(row())
    node = bad
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    errors = _rejected([bad])
    assert [e["loc"] for e in errors] == [["body", "rows", 0, *path]]


def test_the_reference_path_refuses_an_integer_too_large_for_a_float() -> None:
    # a parsed batch skips the JSON guard: validate_row itself names the field
    bad = _arm(row())
    bad["measures"]["transfer_gain"] = 10**400
    bad["covariates"]["distance"] = -(10**400)
    with pytest.raises(BatchRejected) as caught:
        prepare_batch(SPEC, ResultBatch.model_validate({"rows": [bad]}))
    found = {tuple(e["loc"]): e["msg"] for e in caught.value.errors}
    assert set(found) == {
        ("body", "rows", 0, "measures", "transfer_gain"),
        ("body", "rows", 0, "covariates", "distance"),
    }
    assert all("too large for a float" in message for message in found.values())


def test_a_name_with_a_final_newline_is_not_a_name() -> None:
    # Python's $ matches before a final newline; pydantic's pattern does not
    bad = _arm(row())
    bad["producer"]["name"] = "embodiment\n"
    errors = _rejected([bad])
    assert ["body", "rows", 0, "producer", "name"] in [e["loc"] for e in errors]
