"""The fast decoder's types are generated from ``schemas/``: one wire schema (issue 23).

Every bound the compiled decoder checks equals the one pydantic declares, the two accept
the same values at each bound, and changing a declaration changes the decoder (and the
reference validator with it).
"""

from __future__ import annotations

import json
from typing import Annotated, Any

import annotated_types as at
import msgspec
import pytest
from pydantic import StrictInt, StringConstraints, TypeAdapter, ValidationError

from gate_service.ingest import BatchDecoder, validate_batch
from gate_service.ingest.fast_path import _KeyValue, _Producer, _Replicate
from gate_service.ingest.wire_types import model_struct, msgspec_type
from schemas import ExperimentSpec, ProducerInfo, ResultBatch, WireModel
from schemas import results as wire
from schemas.jsonbody import MAX_JSON_INT, MIN_JSON_INT
from tests.utils.factories import PAIRWISE, row

INT64 = {"ge": MIN_JSON_INT, "le": MAX_JSON_INT}


def declared(annotation: Any, metadata: list[Any] | None = None) -> dict[str, Any]:
    """The bounds a pydantic declaration states, read here independently of wire_types:
    annotated_types bounds and StringConstraints lengths, by name."""
    found: dict[str, Any] = {}
    items = list(metadata or [])
    while getattr(annotation, "__metadata__", None) is not None:
        items = [*annotation.__metadata__, *items]
        annotation = annotation.__origin__
    for item in items:
        if isinstance(item, StringConstraints):
            found |= {
                k: getattr(item, k)
                for k in ("min_length", "max_length")
                if getattr(item, k) is not None
            }
        for key in ("ge", "gt", "le", "lt", "min_length", "max_length"):
            if isinstance(item, at.BaseMetadata) and hasattr(item, key):
                found[key] = getattr(item, key)
    return found


def generated(kind: Any) -> dict[str, Any]:
    """The bounds msgspec checks for a type (from msgspec's own introspection)."""
    info = msgspec.inspect.type_info(kind)
    keys = ("ge", "gt", "le", "lt", "min_length", "max_length")
    return {k: getattr(info, k) for k in keys if getattr(info, k, None) is not None}


def test_producer_fields_carry_the_declared_lengths() -> None:
    fields = {f.name: f.type for f in msgspec.inspect.type_info(_Producer).fields}
    assert list(fields) == list(ProducerInfo.model_fields)
    for name, info in ProducerInfo.model_fields.items():
        bounds = declared(info.annotation, info.metadata)
        got = fields[name]
        assert {k: getattr(got, k) for k in ("min_length", "max_length") if getattr(got, k)} == (
            bounds
        ), name
    # the producer name's bounds are its pattern's, checked after decoding
    assert declared(ProducerInfo.model_fields["name"].annotation) == {}


@pytest.mark.parametrize(
    ("what", "declaration", "integer"),
    [
        *[(f"measure {k}", v, k == "count") for k, v in wire.MEASURE_VALUES.items()],
        ("trials", wire.TRIALS_VALUE, True),
        *[(f"covariate {k}", v, False) for k, v in wire.COVARIATE_VALUES.items()],
        ("unit value", wire.KeyValue, False),
    ],
)
def test_every_value_type_carries_the_declared_bounds(
    what: str, declaration: Any, integer: bool
) -> None:
    expected = declared(declaration)
    if integer:  # the decoder's one added rule for integers: 64 bits
        expected = {**INT64, **expected}
    assert generated(msgspec_type(declaration)) == expected, what


def test_the_replicate_and_the_batch_carry_the_declared_bounds() -> None:
    int_part, str_part = msgspec.inspect.type_info(_Replicate).types
    assert {"ge": int_part.ge, "le": int_part.le} == INT64
    assert {"min_length": str_part.min_length, "max_length": str_part.max_length} == declared(
        wire.KeyValue
    )
    assert generated(_KeyValue) == declared(wire.KeyValue)
    rows = ResultBatch.model_fields["rows"]
    spec = ExperimentSpec.model_validate(PAIRWISE)
    batch_type = msgspec.inspect.type_info(BatchDecoder(spec)._decoder.type)
    (rows_field,) = batch_type.fields
    assert {"min_length": rows_field.type.min_length, "max_length": rows_field.type.max_length} == (
        declared(rows.annotation, rows.metadata)
    )


PROBES: list[Any] = [
    -(2**63) - 1, -(2**63), -1, -0.5, 0, 0.0, 1e-9, 0.5, 1, 1.0, 1.0000001, 2, 2.5,
    2**63 - 1, 2**63, True, False, "", "a", "x" * 64, "x" * 65, "x" * 128, "x" * 129,
    "x" * 256, "x" * 257, None,
]


@pytest.mark.parametrize(
    "declaration",
    [*wire.MEASURE_VALUES.values(), wire.TRIALS_VALUE, *wire.COVARIATE_VALUES.values(),
     wire.KeyValue],
)
def test_decoder_and_pydantic_accept_the_same_values(declaration: Any) -> None:
    """At and beyond each bound, msgspec takes a value exactly when pydantic does. An
    integer beyond 64 bits the service refuses (the body guard, before pydantic): an
    integer type refuses it itself; a float type reads it as a float, which the decoder's
    scan for long literals (``fast_path``) sends the slow way, so it is left out there."""
    adapter = TypeAdapter(declaration)
    kind = msgspec_type(declaration)
    decoder = msgspec.json.Decoder(kind)
    reads_floats = isinstance(msgspec.inspect.type_info(kind), msgspec.inspect.FloatType)
    for value in PROBES:
        text = json.dumps(value)
        try:
            adapter.validate_json(text)
            pydantic_takes = True
        except ValidationError:
            pydantic_takes = False
        if isinstance(value, int) and not MIN_JSON_INT <= value <= MAX_JSON_INT:
            if reads_floats:
                continue
            pydantic_takes = False
        try:
            decoder.decode(text)
            msgspec_takes = True
        except msgspec.ValidationError:
            msgspec_takes = False
        assert msgspec_takes == pydantic_takes, (declaration, value)


def _body(transfer: float) -> str:
    return json.dumps({"rows": [row(transfer=transfer)]})


def test_a_changed_bound_in_the_schema_changes_the_decoder(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    spec = ExperimentSpec.model_validate(PAIRWISE)
    assert BatchDecoder(spec).decode(_body(0.7)) is not None
    monkeypatch.setitem(
        wire.MEASURE_VALUES, "proportion", Annotated[wire.MeasureValue, at.Ge(0.0), at.Le(0.5)]
    )
    decoder = BatchDecoder(spec)
    assert decoder.decode(_body(0.7)) is None
    assert decoder.decode(_body(0.4)) is not None
    # the reference path reads the same declaration
    rows = ResultBatch.model_validate_json(_body(0.7)).rows
    _, errors = validate_batch(spec, rows)
    assert [(e.loc, e.msg) for e in errors] == [
        (("rows", 0, "measures", "success_transfer"),
         "a proportion must lie in [0, 0.5], got 0.7"),
    ]


def test_a_changed_model_field_changes_its_struct() -> None:
    class Tight(WireModel):
        version: Annotated[str, StringConstraints(min_length=2, max_length=5)]

    struct = model_struct(Tight, "Tight")
    decode = msgspec.json.Decoder(struct).decode
    assert decode(b'{"version": "12345"}').version == "12345"
    for bad in (b'{"version": "123456"}', b'{"version": "1"}', b'{"version": "1", "x": 1}'):
        with pytest.raises(msgspec.ValidationError):
            decode(bad)


@pytest.mark.parametrize(
    ("declaration", "named"),
    [
        (Annotated[int, at.MultipleOf(2)], "MultipleOf"),
        (Annotated[str, StringConstraints(to_lower=True)], "to_lower"),
        (Annotated[StrictInt | str, at.Ge(0)], "union"),
        # a pattern only where the caller says it checks patterns itself (the producer's)
        (Annotated[str, StringConstraints(pattern=r"^a$")], "pattern"),
    ],
)
def test_a_constraint_the_decoder_cannot_check_is_refused(declaration: Any, named: str) -> None:
    with pytest.raises(TypeError, match=named):
        msgspec_type(declaration)
