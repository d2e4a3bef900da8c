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
        "expected an object with covariate or measure (such as {covariate: d}), got a string "
        "('d')"
    )
    assert "XSpec" not in str(plain_errors(errors))
    # the same for any wire object; a model it cannot name keeps the generic words
    (bootstrap,) = [
        e for e in _errors({"name": "q", "kind": "contrast", "experiment": "e.v1",
                            "measures": ["a", "b"], "bootstrap": 3})
        if e["loc"][-1] == "bootstrap"
    ]
    assert plain_message(bootstrap) == (
        "expected an object with scheme, keys or interval, got a number"
    )
    unknown = {"type": "model_type", "input": [1], "ctx": {"class_name": "Nowhere"}}
    assert plain_message(unknown) == (
        "expected an object of named fields (a mapping such as {name: value}), got a list"
    )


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
    assert detail_text(conflict) == "stored with other values: a 1"
    keys = [{"unit": {"source": "ur5e", "target": "panda"}, "replicate": r} for r in range(5)]
    assert detail_text({"message": "stored", "keys": keys}) == (
        "stored: source ur5e, target panda, replicate 0; source ur5e, target panda, "
        "replicate 1; source ur5e, target panda, replicate 2 and 2 more"
    )
    assert str(ServiceRefused(409, conflict, "posting 1 rows")) == (
        "posting 1 rows: the service refused it (409): stored with other values: a 1"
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
    assert "x: expected an object with covariate or measure" in err and "XSpec" not in err
