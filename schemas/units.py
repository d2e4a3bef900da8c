"""The collapsed unit table: one row per independent unit (DESIGN §5, §10)."""

from __future__ import annotations

from typing import Any

from pydantic import Field

from ._base import WireModel


class UnitRow(WireModel):
    """One independent unit: its replicates collapsed into one value per measure."""

    unit: dict[str, str] = Field(description="unit key -> value, in the experiment's key order")
    n_replicates: int = Field(description="stored rows (replicates) collapsed into this unit")
    measures: dict[str, float | int] = Field(
        description="measure name -> the mean over replicates; a proportion with trials is "
        "pooled successes / pooled trials, its trials count summed"
    )
    covariates: dict[str, Any] = Field(description="covariate name -> the unit's value")


class UnitTable(WireModel):
    """``GET /experiments/{name}/units``: the table of independent units claims use."""

    experiment: str = Field(description="the experiment")
    n_units: int = Field(description="independent units in the table")
    n_rows: int = Field(description="stored rows (replicates) behind them")
    data_hash: str = Field(description="sha256 of the table; verdicts record the one they used")
    units: tuple[UnitRow, ...] = Field(description="one row per unit, sorted by unit key")
