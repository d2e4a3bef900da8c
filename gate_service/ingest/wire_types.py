"""msgspec types generated from the pydantic declarations of ``schemas/``.

The wire schema is written once, in ``schemas/`` (pydantic); the compiled decoder of
``fast_path`` decodes with msgspec types that `msgspec_type` and `model_struct` derive from
those declarations: the same base types, and each bound (``annotated_types`` ``Ge``/``Le``/
``Gt``/``Lt``, ``MinLen``/``MaxLen``, pydantic's ``StringConstraints`` lengths) as a
``msgspec.Meta``. A declaration holding anything else is refused with a TypeError when the
decoder is built, so a constraint added to the schema can never be skipped silently.

Three rules are the decoder's, not the declarations', and are stated here once:

- every integer is bounded to the signed 64-bit range the service takes
  (``schemas.jsonbody``), intersected with the declared bounds;
- a union of an integer and a float (a JSON number) decodes as a float, the form the
  canonical row stores;
- a string's ``pattern`` is not checked by msgspec (a regex per row cost a third of the
  decode): where the caller says it checks them (``patterns_checked``, the producer's
  name), `patterns` lists them and the decoder checks each distinct value after
  decoding; anywhere else a pattern is refused like any other constraint. ``NoNul``
  needs no check, as the decoder sends any body holding ``\\u0000`` the slow way.
"""

from __future__ import annotations

import dataclasses
import types
from collections.abc import Iterable, Mapping
from functools import lru_cache
from types import MappingProxyType
from typing import Annotated, Any, Union, get_args, get_origin

import annotated_types as at
import msgspec
from pydantic import BaseModel, StringConstraints
from pydantic.types import Strict

from schemas import NoNul
from schemas.jsonbody import MAX_JSON_INT, MIN_JSON_INT

#: annotated_types bounds → the msgspec.Meta keyword each becomes
_BOUNDS: dict[type, str] = {
    at.Ge: "ge",
    at.Gt: "gt",
    at.Le: "le",
    at.Lt: "lt",
    at.MinLen: "min_length",
    at.MaxLen: "max_length",
}
#: the StringConstraints fields msgspec checks, and those the decoder checks itself
_STRING_LENGTHS = ("min_length", "max_length")
_STRING_DEFERRED = ("pattern",)


def _union_members(annotation: Any) -> tuple[Any, ...] | None:
    if get_origin(annotation) in (Union, types.UnionType):
        return get_args(annotation)
    return None


def constraints(metadata: Iterable[Any], *, patterns_checked: bool = False) -> dict[str, Any]:
    """The msgspec.Meta keywords of pydantic field metadata (``FieldInfo.metadata`` or an
    ``Annotated`` type's extras); a TypeError names any metadata it cannot translate, and
    a pattern unless the caller checks `patterns` itself (``patterns_checked``)."""
    meta: dict[str, Any] = {}
    for item in metadata:
        if isinstance(item, StringConstraints):
            for field in dataclasses.fields(item):
                value = getattr(item, field.name)
                if value is None or (patterns_checked and field.name in _STRING_DEFERRED):
                    continue
                if field.name not in _STRING_LENGTHS:
                    raise TypeError(
                        f"the fast decoder cannot check StringConstraints.{field.name}"
                    )
                meta[field.name] = value
        elif type(item) in _BOUNDS:
            # each bound's attribute is named as msgspec.Meta's keyword (Ge.ge, MaxLen.max_length)
            key = _BOUNDS[type(item)]
            meta[key] = getattr(item, key)
        elif isinstance(item, at.GroupedMetadata):  # Interval, Len: a group of the bounds
            meta.update(constraints(item, patterns_checked=patterns_checked))
        elif isinstance(item, Strict) and item.strict:
            pass  # msgspec is strict: no str → int, no int → bool
        elif item == NoNul:
            pass  # the decoder refuses every body holding \u0000 (see the module's doc)
        else:
            raise TypeError(f"the fast decoder cannot check the constraint {item!r}")
    return meta


def _split(annotation: Any) -> tuple[Any, list[Any]]:
    """A type and its metadata, ``Annotated`` layers peeled (outer metadata last)."""
    metadata: list[Any] = []
    while get_origin(annotation) is Annotated:
        annotation, *extras = get_args(annotation)
        metadata[:0] = extras
    return annotation, metadata


def _int64(meta: dict[str, Any]) -> dict[str, Any]:
    return {
        **meta,
        "ge": max(meta.get("ge", MIN_JSON_INT), MIN_JSON_INT),
        "le": min(meta.get("le", MAX_JSON_INT), MAX_JSON_INT),
    }


def msgspec_type(
    annotation: Any, metadata: Iterable[Any] = (), *, patterns_checked: bool = False
) -> Any:
    """The msgspec type that accepts what the pydantic ``annotation`` (with the field's
    ``metadata``) accepts, under the module's three rules. A pattern is a TypeError unless
    ``patterns_checked``: the caller then checks `patterns` of the values itself."""
    base, inner = _split(annotation)
    meta = constraints([*inner, *metadata], patterns_checked=patterns_checked)
    members = _union_members(base)
    if members is not None:
        parts = [_split(m) for m in members]
        if {kind for kind, _ in parts} == {int, float}:  # a JSON number: stored as a float
            if any(constraints(extras) for _, extras in parts):
                raise TypeError(f"the fast decoder bounds a number as a whole, not {base!r}")
            base = float
        else:
            if meta:
                raise TypeError(f"the fast decoder cannot bound the union {base!r}")
            union = tuple(msgspec_type(m, patterns_checked=patterns_checked) for m in members)
            return Union[union]  # noqa: UP007 (a runtime-built union)
    elif base is int:
        meta = _int64(meta)
    elif base not in (str, float, bool) and not isinstance(base, type):
        raise TypeError(f"the fast decoder cannot decode {base!r}")
    return Annotated[base, msgspec.Meta(**meta)] if meta else base


def patterns(annotation: Any, metadata: Iterable[Any] = ()) -> list[str]:
    """The regular expressions a value must match, as Python's ``re.fullmatch`` reads them
    (pydantic's ``$`` is the end of the text, which ``re`` writes ``\\Z``)."""
    _, inner = _split(annotation)
    found = [
        item.pattern if isinstance(item.pattern, str) else item.pattern.pattern
        for item in [*inner, *metadata]
        if isinstance(item, StringConstraints) and item.pattern is not None
    ]
    return [p.removesuffix("$") + r"\Z" for p in found]


@lru_cache(maxsize=64)
def declared_bounds(annotation: Any) -> Mapping[str, Any]:
    """The bounds ``annotation`` declares, as msgspec.Meta keywords (``{"ge": 0}``), without
    the decoder's 64-bit rule: what the reference validator checks a value against (kept
    per annotation: it is asked once per value; a changed declaration is another key)."""
    return MappingProxyType(constraints(_split(annotation)[1]))


def model_struct(model: type[BaseModel], name: str) -> Any:
    """A msgspec struct of ``model``'s required fields, with exactly its JSON keys: gc
    off (its fields hold strings and numbers only) and unknown fields refused. Its
    patterns are not in it: the caller checks the `field_patterns` of ``model``."""
    fields = []
    for field_name, info in model.model_fields.items():
        if not info.is_required() or info.alias not in (None, field_name):
            raise TypeError(f"{model.__name__}.{field_name}: the fast decoder wants a plain "
                            "required field")
        kind = msgspec_type(info.annotation, info.metadata, patterns_checked=True)
        fields.append((field_name, kind))
    return msgspec.defstruct(name, fields, forbid_unknown_fields=True, gc=False)


def field_patterns(model: type[BaseModel]) -> dict[str, list[str]]:
    """Each field of ``model`` whose value must match a pattern, and those patterns."""
    found = {n: patterns(f.annotation, f.metadata) for n, f in model.model_fields.items()}
    return {n: p for n, p in found.items() if p}
