"""The collapsed unit table: one row per independent unit (DESIGN §5, §10)."""

from __future__ import annotations

from typing import Any

from ._base import WireModel


class UnitRow(WireModel):
    unit: dict[str, str]
    n_replicates: int
    measures: dict[str, float | int]
    covariates: dict[str, Any]


class UnitTable(WireModel):
    experiment: str
    n_units: int
    n_rows: int
    data_hash: str
    units: tuple[UnitRow, ...]
