"""Result rows and batches (DESIGN §4), and the per-experiment row validator."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated, Any

from pydantic import Field, StrictBool, StrictFloat, StrictInt, StringConstraints

from ._base import Name, WireModel
from .experiments import ExperimentSpec

MAX_BATCH_ROWS = 10_000

KeyValue = Annotated[str, StringConstraints(min_length=1, max_length=256)]
MeasureValue = StrictInt | StrictFloat
CovariateValue = StrictBool | StrictInt | StrictFloat | Annotated[str, StringConstraints(max_length=256)]


class ProducerInfo(WireModel):
    """Who made a row: producer name, its version, and the run that made it."""

    name: Name
    version: Annotated[str, StringConstraints(min_length=1, max_length=64)]
    run_id: Annotated[str, StringConstraints(min_length=1, max_length=128)]


class ResultRow(WireModel):
    """One (independent unit, replicate) observation."""

    unit: dict[Name, KeyValue]
    replicate: StrictInt | KeyValue | None = None
    measures: dict[Name, MeasureValue]
    covariates: dict[Name, CovariateValue] = Field(default_factory=dict)
    producer: ProducerInfo | None = None


class ResultBatch(WireModel):
    """Up to 10,000 rows that land in one transaction, all or none."""

    rows: tuple[ResultRow, ...] = Field(min_length=1, max_length=MAX_BATCH_ROWS)


class IngestResponse(WireModel):
    inserted: int
    duplicates: int


@dataclass(frozen=True)
class RowError:
    """One violation, located like a pydantic error: ``("rows", 3, "measures", "x")``."""

    loc: tuple[str | int, ...]
    msg: str
    type: str

    def as_detail(self) -> dict[str, Any]:
        return {"loc": list(self.loc), "msg": self.msg, "type": self.type}


@dataclass(frozen=True)
class CanonicalRow:
    """A validated row in the canonical text form the store keeps and compares."""

    unit_key: str
    replicate: str
    measures: str
    covariates: str
    unit: dict[str, str]


def canonical_json(value: Any) -> str:
    """Deterministic JSON: sorted keys, no whitespace, floats as repr (round-trips exactly)."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def replicate_text(replicate: int | str | None) -> str:
    """Replicates are stored as tagged text so 0 and "0" stay distinct and None is ''."""
    if replicate is None:
        return ""
    if isinstance(replicate, int):
        return f"i:{replicate}"
    return f"s:{replicate}"


def replicate_value(text: str) -> int | str | None:
    if text == "":
        return None
    tag, value = text[:2], text[2:]
    return int(value) if tag == "i:" else value


def _measure_error(kind: str, value: int | float) -> str | None:
    if kind == "count":
        if not isinstance(value, int) or value < 0:
            return f"a count must be a non-negative integer, got {value!r}"
        return None
    if not math.isfinite(value):
        return f"must be finite, got {value!r}"
    if kind == "proportion" and not 0.0 <= value <= 1.0:
        return f"a proportion must lie in [0, 1], got {value!r}"
    return None


def _covariate_error(kind: str, value: bool | int | float | str) -> str | None:
    if kind == "bool":
        return None if isinstance(value, bool) else f"must be a boolean, got {value!r}"
    if kind == "category":
        return None if isinstance(value, str) else f"must be a string category, got {value!r}"
    if isinstance(value, bool) or not isinstance(value, int | float):
        return f"must be a real number, got {value!r}"
    return None if math.isfinite(value) else f"must be finite, got {value!r}"


def _key_errors(
    where: tuple[str | int, ...], got: Sequence[str], declared: Sequence[str], what: str
) -> list[RowError]:
    errors = []
    for name in sorted(set(declared) - set(got)):
        errors.append(RowError((*where, name), f"missing {what} {name!r}", "missing"))
    for name in sorted(set(got) - set(declared)):
        errors.append(
            RowError((*where, name), f"{what} {name!r} is not declared by the experiment", "extra")
        )
    return errors


def validate_row(spec: ExperimentSpec, row: ResultRow, index: int) -> list[RowError]:
    """Check one row against its experiment: keys, replicate, measure and covariate types."""
    base: tuple[str | int, ...] = ("rows", index)
    errors = _key_errors((*base, "unit"), list(row.unit), spec.unit_keys, "unit key")
    if spec.replicate_key is None and row.replicate is not None:
        errors.append(
            RowError((*base, "replicate"), "the experiment declares no replicate key", "extra")
        )
    if spec.replicate_key is not None and row.replicate is None:
        errors.append(
            RowError(
                (*base, "replicate"),
                f"the experiment declares replicate key {spec.replicate_key!r}",
                "missing",
            )
        )
    errors += _key_errors((*base, "measures"), list(row.measures), list(spec.measures), "measure")
    for name, value in row.measures.items():
        measure = spec.measures.get(name)
        message = None if measure is None else _measure_error(measure.type, value)
        if message:
            errors.append(RowError((*base, "measures", name), message, "value_error"))
    errors += _key_errors(
        (*base, "covariates"), list(row.covariates), list(spec.covariates), "covariate"
    )
    for name, value in row.covariates.items():
        kind = spec.covariates.get(name)
        message = None if kind is None else _covariate_error(kind, value)
        if message:
            errors.append(RowError((*base, "covariates", name), message, "value_error"))
    for measure_name, measure in spec.measures.items():
        trials = row.measures.get(measure.trials) if measure.trials else None
        if measure.trials and trials == 0:
            errors.append(
                RowError(
                    (*base, "measures", measure.trials),
                    f"trials of {measure_name!r} must be positive",
                    "value_error",
                )
            )
    return errors


def canonical_row(spec: ExperimentSpec, row: ResultRow) -> CanonicalRow:
    """The stored form of a valid row: reals as floats, counts as ints, keys sorted."""
    measures = {
        name: (int(value) if spec.measures[name].type == "count" else float(value))
        for name, value in row.measures.items()
    }
    covariates = {
        name: (float(value) if spec.covariates[name] == "real" else value)
        for name, value in row.covariates.items()
    }
    unit = {key: row.unit[key] for key in spec.unit_keys}
    return CanonicalRow(
        unit_key=canonical_json([unit[key] for key in spec.unit_keys]),
        replicate=replicate_text(row.replicate),
        measures=canonical_json(measures),
        covariates=canonical_json(covariates),
        unit=unit,
    )


def validate_batch(
    spec: ExperimentSpec, rows: Sequence[ResultRow]
) -> tuple[list[CanonicalRow], list[RowError]]:
    """Validate every row, then check covariates agree across the replicates of a unit.

    Returns the canonical rows (only meaningful when there are no errors) and all errors.
    """
    errors: list[RowError] = []
    canonical: list[CanonicalRow] = []
    for index, row in enumerate(rows):
        row_errors = validate_row(spec, row, index)
        errors += row_errors
        if not row_errors:
            canonical.append(canonical_row(spec, row))
    if errors:
        return canonical, errors
    first: dict[str, tuple[int, str]] = {}
    for index, row in enumerate(canonical):
        seen = first.setdefault(row.unit_key, (index, row.covariates))
        if seen[1] != row.covariates:
            errors.append(
                RowError(
                    ("rows", index, "covariates"),
                    f"covariates differ from row {seen[0]} of the same unit {row.unit}; "
                    "covariates are unit-level facts and must agree across replicates",
                    "covariate_mismatch",
                )
            )
    return canonical, errors
