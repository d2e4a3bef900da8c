"""Wire models shared by the gate service and its producers.

A leaf package: it imports pydantic and nothing of the service or producers,
so a producer in any language can validate against the exported JSON Schemas.
"""

from ._base import NAME_PATTERN, Name, NoNul, WireModel
from .canonical import canonical_json, decode_unit_key, encode_unit_key, unit_key_values
from .claims import (
    AssociationClaim,
    BeatsBaselineClaim,
    BootstrapSpec,
    ClaimEnvelope,
    ClaimInfo,
    ClaimSpec,
    ContrastClaim,
    FlatnessClaim,
    OverdispersionClaim,
    Registration,
    VarianceComponentsClaim,
)
from .entities import Entity, EntityAttributes, EntityInfo
from .experiments import ExperimentInfo, ExperimentRoles, ExperimentSpec, MeasureSpec
from .responses import Health, ResultsPage, StoredKeys
from .results import MAX_BATCH_ROWS, IngestResponse, ProducerInfo, ResultBatch, ResultRow
from .units import UnitRow, UnitTable
from .verdicts import Dashboard, DashboardSummary, Evaluation, Verdict

__all__ = [
    "MAX_BATCH_ROWS",
    "NAME_PATTERN",
    "AssociationClaim",
    "BeatsBaselineClaim",
    "BootstrapSpec",
    "ClaimEnvelope",
    "ClaimInfo",
    "ClaimSpec",
    "ContrastClaim",
    "Dashboard",
    "DashboardSummary",
    "Entity",
    "EntityAttributes",
    "EntityInfo",
    "Evaluation",
    "ExperimentInfo",
    "ExperimentRoles",
    "ExperimentSpec",
    "FlatnessClaim",
    "Health",
    "IngestResponse",
    "MeasureSpec",
    "Name",
    "NoNul",
    "OverdispersionClaim",
    "ProducerInfo",
    "Registration",
    "ResultBatch",
    "ResultRow",
    "ResultsPage",
    "StoredKeys",
    "UnitRow",
    "UnitTable",
    "VarianceComponentsClaim",
    "Verdict",
    "WireModel",
    "canonical_json",
    "decode_unit_key",
    "encode_unit_key",
    "unit_key_values",
]
