"""The evaluator's data types, its result, and the helpers every claim kind shares.

`Evaluation` holds every Verdict field that the evaluation itself decides;
the service adds the claim's identity, hashes and timestamps. `Report` is
the mutable accumulator a kind fills in as it goes, so that an
`Inconclusive` raised anywhere still yields an Evaluation with the counts
and tests gathered up to that point.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from schemas import ExperimentSpec, UnitTable
from schemas.claims import BaselineResult, BootstrapReport, MetricValue, PowerReport

VerdictName = Literal["pass", "fail", "inconclusive", "descriptive"]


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


@dataclass(frozen=True)
class Evaluation:
    """Every Verdict field the evaluation decides (the service adds the rest).

    All numbers are Python floats/ints and finite; undefined values are None.
    """

    verdict: VerdictName
    reason: str
    metric: MetricValue | None = None
    baselines: tuple[BaselineResult, ...] = ()
    strongest_baseline: str | None = None
    estimate: float | None = None
    ci: tuple[float, float] | None = None
    ci_level: float = 0.95
    p_boot: float | None = None
    n_units: int = 0
    n_rows: int = 0
    n_clusters: int | None = None
    unit: tuple[str, ...] = ()
    unit_exception: str | None = None
    bootstrap: BootstrapReport | None = None
    tests: dict[str, Any] = field(default_factory=dict)
    power: PowerReport | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (nested wire models dumped); serialises with allow_nan=False."""
        out: dict[str, Any] = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if isinstance(value, tuple) and name == "baselines":
                value = [b.model_dump(mode="json") for b in value]
            elif hasattr(value, "model_dump"):
                value = value.model_dump(mode="json")
            elif isinstance(value, tuple):
                value = list(value)
            out[name] = value
        return out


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


# ---------------------------------------------------------------- accumulator


@dataclass
class Report:
    """What a kind has established so far; `build` turns it into an Evaluation."""

    unit: tuple[str, ...]
    unit_exception: str | None
    ci_level: float
    n_units: int = 0
    n_rows: int = 0
    n_clusters: int | None = None
    metric: MetricValue | None = None
    baselines: list[BaselineResult] = field(default_factory=list)
    strongest_baseline: str | None = None
    estimate: float | None = None
    ci: tuple[float, float] | None = None
    p_boot: float | None = None
    bootstrap: BootstrapReport | None = None
    tests: dict[str, Any] = field(default_factory=dict)
    power: PowerReport | None = None

    def build(self, verdict: VerdictName, reason: str) -> Evaluation:
        ci = None
        if self.ci is not None:
            low, high = finite(self.ci[0]), finite(self.ci[1])
            ci = None if low is None or high is None else (low, high)
        return Evaluation(
            verdict=verdict,
            reason=reason,
            metric=self.metric,
            baselines=tuple(self.baselines),
            strongest_baseline=self.strongest_baseline,
            estimate=finite(self.estimate),
            ci=ci,
            ci_level=float(self.ci_level),
            p_boot=finite(self.p_boot),
            n_units=int(self.n_units),
            n_rows=int(self.n_rows),
            n_clusters=None if self.n_clusters is None else int(self.n_clusters),
            unit=tuple(self.unit),
            unit_exception=self.unit_exception,
            bootstrap=self.bootstrap,
            tests=clean(self.tests),
            power=self.power,
        )


def metric_value(name: str, value: Any) -> MetricValue:
    return MetricValue(name=name, value=finite(value))
