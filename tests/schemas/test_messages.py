"""Plain validation messages: one sentence naming the field and what is expected."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from gate_service.cli import main
from producers.client import ServiceRefused, detail_text
from schemas import ClaimEnvelope
from schemas.messages import plain_errors, plain_message


def _errors(body: dict[str, object]) -> list[dict[str, object]]:
    with pytest.raises(ValidationError) as raised:
        ClaimEnvelope.model_validate({"claim": body})
    return [dict(e) for e in raised.value.errors()]


def test_a_string_where_an_object_belongs_says_so() -> None:
    errors = _errors(
        {"name": "q", "kind": "association", "experiment": "e.v1", "outcome": "y", "x": "d"}
    )
    (error,) = [e for e in errors if e["loc"][-1] == "x"]
    assert plain_message(error) == (
        "expected an object of named fields (a mapping such as {name: value}), got a string ('d')"
    )
    assert "XSpec" not in str(plain_errors(errors))


def test_other_messages_are_kept() -> None:
    error = {"type": "missing", "loc": ("name",), "msg": "Field required"}
    assert plain_message(error) == "Field required"
    assert plain_errors([error]) == [error]


def test_the_service_details_read_as_sentences() -> None:
    located = [
        {"loc": ["body", "rows", 3, "measures", "n_eval"], "msg": "a count", "type": "x"},
        {"loc": ["body", "rows", 4], "msg": "other", "type": "x"},
    ]
    assert detail_text(located) == "rows.3.measures.n_eval: a count (and 1 more)"
    conflict = {"message": "stored with other values", "keys": [{"unit": {"a": "1"}}]}
    assert detail_text(conflict) == 'stored with other values: {"unit": {"a": "1"}}'
    assert str(ServiceRefused(409, conflict, "posting 1 rows")) == (
        "posting 1 rows: the service refused it (409): stored with other values: "
        '{"unit": {"a": "1"}}'
    )


def test_the_cli_line_names_the_field_in_plain_words(
    tmp_path: pytest.TempPathFactory, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "claims.yaml"  # type: ignore[operator]
    path.write_text(
        "claims:\n  - {name: q, kind: association, experiment: e.v1, outcome: y, x: d}\n"
    )
    assert main(["plan", str(path), "--effect", "0.3"]) == 2
    err = capsys.readouterr().err
    assert "x: expected an object of named fields" in err and "XSpec" not in err
