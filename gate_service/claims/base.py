"""The evaluator's data types, its result, and the helpers every claim kind shares.

`Evaluation` (the wire model in `schemas.verdicts`) lists every Verdict
field that the evaluation itself decides; the service adds the claim's
identity, hashes and timestamps. `Report` is that same model, mutable: the
accumulator a kind fills in as it goes, so that an `Inconclusive` raised
anywhere still yields an Evaluation with the counts and tests gathered up to
that point. Neither lists the fields again.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict

from schemas import ExperimentSpec, UnitTable
from schemas.verdicts import Evaluation, MetricValue, VerdictName


class ClaimRefused(ValueError):
    """The spec is inconsistent with the experiment or the data (HTTP 422).

    The message starts with the offending field path, e.g. ``"unit: ..."``.
    """


class Inconclusive(Exception):
    """Raised inside a kind when the data cannot decide the claim; carries the reason."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


@dataclass(frozen=True)
class RawRow:
    """One stored (unit, replicate) row, as ingested."""

    unit: Mapping[str, str]
    replicate: int | str | None
    measures: Mapping[str, float]
    covariates: Mapping[str, Any]


@dataclass(frozen=True)
class ClaimData:
    """Everything a claim is evaluated on.

    Attributes:
        experiment: the registered experiment.
        table: the collapsed unit table (one row per independent unit).
        rows: raw replicate rows; required only when `needs_rows(spec)`.
        entities: kind -> entity name -> attributes (``class``, ``features``).
    """

    experiment: ExperimentSpec
    table: UnitTable
    rows: Sequence[RawRow] | None = None
    entities: Mapping[str, Mapping[str, Mapping[str, Any]]] = field(default_factory=dict)


# ---------------------------------------------------------------- numbers


def finite(value: Any) -> float | None:
    """A finite Python float, or None for None / NaN / inf."""
    if value is None:
        return None
    number = float(value)
    return number if math.isfinite(number) else None


def clean(value: Any) -> Any:
    """Recursively convert numpy scalars/arrays to Python values, non-finite floats to None."""
    if isinstance(value, Mapping):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return [clean(v) for v in value.tolist()]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return finite(value)
    return value


def signed(value: float) -> str:
    """``+0.067`` style."""
    return f"{value:+.3f}"


def plain(value: float) -> str:
    return f"{value:.3f}"


def pvalue(value: float) -> str:
    return f"{value:.2g}" if value >= 1e-4 else f"{value:.1e}"


def p_text(value: float) -> str:
    """``p = 0.016``, or ``p < 1e-16`` where the value underflows."""
    return "p < 1e-16" if value < 1e-16 else f"p = {pvalue(value)}"


def interval(ci: tuple[float, float]) -> str:
    return f"[{signed(ci[0])}, {signed(ci[1])}]"


def level_text(alpha: float) -> str:
    """``95%`` for alpha 0.05."""
    return f"{100.0 * (1.0 - alpha):g}%"


# ---------------------------------------------------------------- decisions only

#: Whether evaluations add their report-only extras (`decisions_only`).
_EXTRAS: ContextVar[bool] = ContextVar("gate_claims_report_extras", default=True)


@contextmanager
def decisions_only() -> Iterator[None]:
    """Within this block, evaluations skip what only the report reads and no verdict
    rests on: today the design simulation of a cluster, crossed or shared association
    (``tests["design_simulation"]``, the units needed; about 0.4-0.7 s of CPU on 812
    pairs). Every verdict, interval, p and power is the same as outside it (tested).
    For calibration studies that count thousands of verdicts (`calibration.run`,
    `benchmarks/sequential.py`), never for a verdict that is stored or shown."""
    token = _EXTRAS.set(False)
    try:
        yield
    finally:
        _EXTRAS.reset(token)


def report_extras() -> bool:
    """False inside `decisions_only`."""
    return _EXTRAS.get()


# ---------------------------------------------------------------- accumulator


class Report(Evaluation):
    """An `Evaluation` under construction: what a kind has established so far.

    Mutable and unvalidated while a kind fills it in (numpy scalars and NaN
    are fine here); `build` decides the verdict and returns the validated,
    frozen Evaluation with every number a finite Python float/int or None.
    The verdict and reason are only decided by `build`.
    """

    model_config = ConfigDict(frozen=False, validate_assignment=False)

    verdict: VerdictName = "inconclusive"
    reason: str = ""

    def build(self, verdict: VerdictName, reason: str) -> Evaluation:
        values = {name: clean_field(getattr(self, name)) for name in Evaluation.model_fields}
        if values["ci"] is not None and None in values["ci"]:
            values["ci"] = None  # an interval with an undefined end is no interval
        values.update(verdict=verdict, reason=reason)
        return Evaluation(**values)


def clean_field(value: Any) -> Any:
    """`clean` for a report field: nested wire models are kept as they are."""
    if isinstance(value, BaseModel):
        return value
    if isinstance(value, list | tuple):
        return [clean_field(v) for v in value]
    return clean(value)


def metric_value(name: str, value: Any) -> MetricValue:
    return MetricValue(name=name, value=finite(value))
