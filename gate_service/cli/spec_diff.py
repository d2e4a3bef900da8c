"""What changed between two versions of a claim spec, field by field.

``gate check`` looks up the claim's latest stored version before it posts one; when the
service answers with a new version, the fields that made it new are printed under the
claim's line (``version 2 (was 1): expect: "pass" → "fail"``), so a version bump never
goes unexplained. Both specs are compared as the service stores them (validated, with
their defaults), so a field written out at its default is no change.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

#: How a field absent from one side reads.
UNSET = "(unset)"


def _flat(value: Any, prefix: str = "") -> dict[str, Any]:
    """Nested mappings as dotted paths; lists and scalars are values of their own."""
    if isinstance(value, Mapping) and value:
        out: dict[str, Any] = {}
        for key in value:
            out.update(_flat(value[key], f"{prefix}.{key}" if prefix else str(key)))
        return out
    return {prefix: value}


def _text(value: Any) -> str:
    return json.dumps(value, ensure_ascii=False, sort_keys=True)


def spec_diff(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """``path: old → new`` for every field that differs, in sorted path order; a field only
    one side has reads ``(unset)`` on the other."""
    before, after = _flat(old), _flat(new)
    lines = []
    for path in sorted(set(before) | set(after)):
        a = _text(before[path]) if path in before else UNSET
        b = _text(after[path]) if path in after else UNSET
        if a != b:
            lines.append(f"{path}: {a} → {b}")
    return lines
