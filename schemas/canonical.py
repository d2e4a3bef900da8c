"""The canonical JSON text that the service stores, compares and hashes.

It lives in the wire package because both sides must agree on it byte for byte.
"""

from __future__ import annotations

import json
from typing import Any


def canonical_json(value: Any) -> str:
    """Deterministic JSON: sorted keys, no whitespace, floats as repr (round-trips exactly)."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)
