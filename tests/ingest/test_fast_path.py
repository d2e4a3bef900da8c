"""The ingest fast path must decide exactly as the reference path (pydantic + validate_row)."""

from __future__ import annotations

import json
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from gate_service.ingest import BatchRejected, prepare_batch, validate_batch
from gate_service.ingest.batch import _fast
from schemas import ExperimentSpec, ResultBatch
from schemas.experiments import MeasureSpec
from schemas.jsonbody import json_body_errors
from tests.utils.factories import PAIRWISE, row

SPEC = ExperimentSpec.model_validate(
    {**PAIRWISE, "covariates": {**PAIRWISE["covariates"], "source_class": "category"}}
)

ODD = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-3, max_value=3),
    st.sampled_from([0.0, -0.0, 0.5, 1.0, 1.5, -0.1, 1e308, 2**70, 2**63, 10**400]),
    st.sampled_from([2**63 - 1, -(2**63), -(2**63) - 1, 10**19 - 1, 10**18, 10**17, 1e18]),
    st.sampled_from([1e-05, 2.5e-07, 1e16, 0.0001, 10.00001, 0.1 + 0.2, 5e-324]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(["", "x", "panda", 'q"uote', "back\\slash", "ü", "a" * 257, "Bad Name"]),
    st.sampled_from(["\ud800", "a\udc00", "embodiment\n", "-0.0", "0.0000", "},{"]),
    # fresh containers for every example: _apply writes into nested dicts, and a shared
    # one would grow across examples (even into a cycle)
    st.builds(lambda: [1]),
    st.builds(lambda: {"a": 1}),
)


def reference(body: str) -> tuple[Any, ...] | None:
    """The service's decision on a body: its JSON guard, then pydantic and validate_row."""
    if json_body_errors(body):
        return None
    try:
        batch = ResultBatch.model_validate_json(body)
    except ValidationError:
        return None
    canonical, errors = validate_batch(SPEC, batch.rows)
    return None if errors else tuple(canonical)


#: Every place in a row the tests change: both the random and the exhaustive test use it.
PATHS = [
    ("unit", "source"),
    ("unit", "target"),
    ("unit", "extra"),
    ("replicate",),
    ("measures", "success_transfer"),
    ("measures", "n_eval"),
    ("measures", "transfer_gain"),
    ("measures", "other"),
    ("covariates", "distance"),
    ("covariates", "class_match"),
    ("covariates", "source_class"),
    ("producer", "name"),
    ("producer", "version"),
    ("producer", "run_id"),
    ("producer",),
    ("covariates",),
    ("weird",),
]


def _mutations() -> st.SearchStrategy[dict[str, Any]]:
    paths = st.sampled_from(PATHS)
    return st.lists(st.tuples(paths, ODD, st.booleans()), max_size=3).map(_apply)


def _apply(changes: list[tuple[tuple[str, ...], Any, bool]]) -> dict[str, Any]:
    out = row()
    out["covariates"]["source_class"] = "arm"
    for path, value, delete in changes:
        node = out
        for key in path[:-1]:
            if not isinstance(node.get(key), dict):
                node[key] = {}
            node = node[key]
        if delete:
            node.pop(path[-1], None)
        else:
            node[path[-1]] = value
    return out


@settings(max_examples=400, deadline=None)
@given(st.lists(_mutations(), min_size=1, max_size=3))
def test_fast_path_agrees_with_the_reference(rows: list[dict[str, Any]]) -> None:
    body = json.dumps({"rows": rows})
    expected = reference(body)
    fast = _fast(SPEC, body)
    if fast is not None:
        assert expected is not None, f"fast path accepted what the reference refuses: {body}"
        assert tuple(fast.rows) == expected
    try:
        prepared = prepare_batch(SPEC, body)
    except BatchRejected:
        # refused: either invalid, or only covariates disagree across replicates
        if expected is not None:
            assert len({r.unit_key for r in expected}) < len(expected)
        return
    assert expected is not None and tuple(prepared.rows) == expected


def test_valid_rows_take_the_fast_path() -> None:
    rows = [row(), row(seed=1), row("a", "b", "s1")]
    for r in rows:
        r["covariates"]["source_class"] = "arm"
    assert _fast(SPEC, json.dumps({"rows": rows})) is not None
    assert _fast(SPEC, json.dumps({"rows": [{**rows[0], "replicate": True}]})) is None


def test_measure_spec_is_strict() -> None:
    assert MeasureSpec(type="real").trials is None


SINGLE_VALUES = [
    None,
    True,
    False,
    -1,
    0,
    1,
    3,
    0.0,
    -0.0,
    1e-05,
    1e16,
    0.5,
    1.0,
    1.5,
    -0.1,
    1e308,
    2**70,
    2**63,
    2**63 - 1,
    -(2**63) - 1,
    10**19 - 1,
    10**18,
    10**17,
    1e18,
    10**400,
    float("nan"),
    float("inf"),
    "",
    "x",
    "panda",
    'q"uote',
    "back\\slash",
    "ü",
    "a" * 256,
    "a" * 257,
    "Bad Name",
    "\ud800",
    "embodiment\n",
    "},{",
    [1],
    {"a": 1},
]


def test_every_single_change_is_decided_as_the_reference_decides() -> None:
    for path in PATHS:
        for value in SINGLE_VALUES:
            for delete in (False, True):
                body = json.dumps({"rows": [_apply([(path, value, delete)])]})
                expected = reference(body)
                fast = _fast(SPEC, body)
                if fast is not None:
                    assert expected is not None, body
                    assert tuple(fast.rows) == expected, body
