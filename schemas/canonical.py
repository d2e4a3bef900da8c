"""The canonical JSON text that the service stores, compares and hashes.

It lives in the wire package because both sides must agree on it byte for byte.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from typing import Any


def canonical_json(value: Any) -> str:
    """Deterministic JSON: sorted keys, no whitespace, floats as repr (round-trips exactly)."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


# The unit key codec: a unit key is stored (and compared, and sorted) as the canonical JSON
# list of its values in the experiment's ``unit_keys`` order, e.g. ``["ant","cheetah"]``.
# These three are the only places that text is written or read back.


def encode_unit_key(values: Iterable[str]) -> str:
    """The stored text of a unit key, from its values in ``unit_keys`` order."""
    return canonical_json(list(values))


def unit_key_values(text: str) -> list[str]:
    """The values of a stored unit key, in ``unit_keys`` order."""
    values: list[str] = json.loads(text)
    return values


def decode_unit_key(text: str, keys: Sequence[str]) -> dict[str, str]:
    """A stored unit key as the unit it names: ``{key: value}`` over ``keys`` (the
    experiment's ``unit_keys``); raises ValueError when the counts differ."""
    return dict(zip(keys, unit_key_values(text), strict=True))
