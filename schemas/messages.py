"""Validation messages in plain words: pydantic's about its own classes, rewritten.

pydantic says ``Input should be a valid dictionary or instance of XSpec`` where a field
wants an object; the class name means nothing to a user. `plain_message` says what is
expected (the object's field names, and the value given as the first one's, as an
example) and what was given instead; every other message is kept as it is.
"""

from __future__ import annotations

import sys
from typing import Any

#: pydantic error types that mean "an object (a mapping) was expected".
OBJECT_EXPECTED = frozenset({"model_type", "model_attributes_type", "dict_type"})

_KINDS = {
    str: "a string",
    bool: "true or false",
    int: "a number",
    float: "a number",
    list: "a list",
    tuple: "a list",
    type(None): "null",
}


def given(value: Any) -> str:
    """What a value is, in words: 'a string ('distance')', 'a list', 'null'."""
    kind = next((word for t, word in _KINDS.items() if type(value) is t), "a value")
    if isinstance(value, str):
        shown = value if len(value) <= 40 else value[:37] + "..."
        return f"{kind} ({shown!r})"
    return kind


def _fields(class_name: Any) -> list[str]:
    """The field names of the wire model `class_name` (none for an unknown name)."""
    if not class_name:
        return []
    # the wire modules loaded by now (the model that failed is in one); none imported here
    for name, module in list(sys.modules.items()):
        if name == "schemas" or name.startswith("schemas."):
            found = getattr(getattr(module, str(class_name), None), "model_fields", None)
            if isinstance(found, dict):
                return list(found)
    return []


def plain_message(error: dict[str, Any]) -> str:
    """The message of one pydantic error item, in plain words."""
    if error.get("type") in OBJECT_EXPECTED:
        value = error.get("input")
        fields = _fields((error.get("ctx") or {}).get("class_name"))
        if not fields:
            return (
                "expected an object of named fields (a mapping such as {name: value}), got "
                f"{given(value)}"
            )
        example = (
            f" (such as {{{fields[0]}: {value}}})" if isinstance(value, str) and value else ""
        )
        names = fields[0] if len(fields) == 1 else f"{', '.join(fields[:-1])} or {fields[-1]}"
        return f"expected an object with {names}{example}, got {given(value)}"
    return str(error.get("msg", ""))


def plain_errors(errors: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The error items with their ``msg`` in plain words (locations and types kept)."""
    return [
        {**{k: v for k, v in e.items() if k != "ctx"}, "msg": plain_message(e)}
        if e.get("type") in OBJECT_EXPECTED
        else e
        for e in errors
    ]
