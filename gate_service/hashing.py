"""Content hashes of the gate: one place for how a spec, a unit table or a data state
is turned into its ``sha256:...`` identity.

`canonical_json` is defined in `schemas` because producers and the service must agree
on it byte for byte; this module only hashes.
"""

from __future__ import annotations

import hashlib
from typing import Any

from schemas import canonical_json


def sha256_text(text: str) -> str:
    """``sha256:<hex>`` of the UTF-8 encoding of `text`."""
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


def content_hash(value: Any) -> str:
    """The hash of a JSON-ready value's canonical JSON (sorted keys, no whitespace)."""
    return sha256_text(canonical_json(value))
