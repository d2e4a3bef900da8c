"""Ingestion: a raw JSON batch → checked, canonical rows for ``db/`` (DESIGN §3, §4).

``prepare_batch`` is the entry point. It takes the strict fast path (``fast_path``)
when every row is valid and falls back to pydantic plus the reference validator
(``canonical``) for located error messages; ``batch`` adds the checks across rows.
"""

from .batch import BatchRejected, PreparedBatch, prepare_batch
from .canonical import (
    CanonicalRow,
    ProducerKey,
    RowError,
    canonical_row,
    replicate_text,
    replicate_value,
    validate_batch,
    validate_row,
)
from .fast_path import BatchDecoder, decoder_for

__all__ = [
    "BatchRejected",
    "CanonicalRow",
    "PreparedBatch",
    "ProducerKey",
    "BatchDecoder",
    "RowError",
    "canonical_row",
    "decoder_for",
    "prepare_batch",
    "replicate_text",
    "replicate_value",
    "validate_batch",
    "validate_row",
]
