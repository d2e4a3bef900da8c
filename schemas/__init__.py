"""Wire models shared by the gate service and its producers.

A leaf package: it imports pydantic and nothing of the service or producers,
so a producer in any language can validate against the exported JSON Schemas.
"""

from ._base import NAME_PATTERN, Name, WireModel
from .claims import (
    AssociationClaim,
    BeatsBaselineClaim,
    BootstrapSpec,
    ClaimEnvelope,
    ClaimSpec,
    ContrastClaim,
    FlatnessClaim,
    OverdispersionClaim,
    VarianceComponentsClaim,
    Verdict,
)
from .entities import Entity, EntityAttributes, EntityInfo
from .experiments import ExperimentInfo, ExperimentSpec, MeasureSpec
from .results import (
    MAX_BATCH_ROWS,
    BatchRejected,
    CanonicalRow,
    IngestResponse,
    PreparedBatch,
    ProducerInfo,
    ResultBatch,
    ResultRow,
    RowError,
    canonical_json,
    prepare_batch,
    replicate_text,
    replicate_value,
    validate_batch,
    validate_row,
)
from .units import UnitRow, UnitTable

__all__ = [
    "MAX_BATCH_ROWS",
    "NAME_PATTERN",
    "AssociationClaim",
    "BatchRejected",
    "BeatsBaselineClaim",
    "BootstrapSpec",
    "CanonicalRow",
    "ClaimEnvelope",
    "ClaimSpec",
    "ContrastClaim",
    "Entity",
    "EntityAttributes",
    "EntityInfo",
    "ExperimentInfo",
    "ExperimentSpec",
    "FlatnessClaim",
    "IngestResponse",
    "MeasureSpec",
    "Name",
    "OverdispersionClaim",
    "PreparedBatch",
    "ProducerInfo",
    "ResultBatch",
    "ResultRow",
    "RowError",
    "UnitRow",
    "UnitTable",
    "VarianceComponentsClaim",
    "Verdict",
    "WireModel",
    "canonical_json",
    "prepare_batch",
    "replicate_text",
    "replicate_value",
    "validate_batch",
    "validate_row",
]
