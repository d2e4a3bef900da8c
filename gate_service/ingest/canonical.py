"""The canonical row form the store keeps and compares, and the reference path to it.

``validate_row`` checks one parsed ``ResultRow`` against its experiment and reports every
violation with its location; ``canonical_row`` turns a valid row into its stored text.
The fast path (``fast_path.py``) must agree with these two exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

from schemas import ExperimentSpec, ResultRow, canonical_json, encode_unit_key
from schemas.results import MEASURE_VALUES, TRIALS_VALUE

from .wire_types import declared_bounds

#: A row's producer as (name, version, run_id), None when the row names none.
ProducerKey = tuple[str, str, str] | None


@dataclass(frozen=True)
class RowError:
    """One violation, located like a pydantic error: ``("rows", 3, "measures", "x")``."""

    loc: tuple[str | int, ...]
    msg: str
    type: str

    def as_detail(self) -> dict[str, Any]:
        return {"loc": list(self.loc), "msg": self.msg, "type": self.type}


class CanonicalRow(NamedTuple):
    """A validated row in the canonical text form the store keeps and compares.

    A named tuple rather than a frozen dataclass: the fast path makes one per ingested
    row, and a tuple is built several times faster.
    """

    unit_key: str
    replicate: str
    measures: str
    covariates: str
    #: the unit key's values, in the experiment's ``unit_keys`` order, and those keys
    unit_values: tuple[str, ...]
    unit_keys: tuple[str, ...]

    @property
    def unit(self) -> dict[str, str]:
        return dict(zip(self.unit_keys, self.unit_values, strict=True))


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


def _too_large(value: int) -> str:
    sign = "-" if value < 0 else ""
    return f"an integer too large for a float ({sign}2**{value.bit_length() - 1} or beyond): a real is a finite 64-bit float"


def _measure_error(kind: str, value: int | float) -> str | None:
    # the bounds are the declarations' (``schemas.results``), read when a row is checked,
    # as the fast decoder is generated from them
    if kind == "count":
        if not isinstance(value, int) or value < declared_bounds(MEASURE_VALUES["count"])["ge"]:
            return f"a count must be a non-negative integer, got {value!r}"
        return None
    if isinstance(value, int) and not _fits_float(value):
        return _too_large(value)
    if not math.isfinite(value):
        return f"must be finite, got {value!r}"
    if kind == "proportion":
        bounds = declared_bounds(MEASURE_VALUES["proportion"])
        if not bounds["ge"] <= value <= bounds["le"]:
            return (
                f"a proportion must lie in [{bounds['ge']:g}, {bounds['le']:g}], got {value!r}"
            )
    return None


def _too_few_trials(trials: int | float | None) -> bool:
    """Whether trials that a count may hold are fewer than a proportion's trials may be
    (by the declarations: 0). A whole float counts too (it also fails as a count)."""
    if trials is None:
        return False
    least_count = declared_bounds(MEASURE_VALUES["count"])["ge"]
    least_trials = declared_bounds(TRIALS_VALUE)["ge"]
    return bool(least_count <= trials < least_trials and trials == int(trials))


def _fits_float(value: int) -> bool:
    try:
        float(value)
    except OverflowError:
        return False
    return True


def _covariate_error(kind: str, value: bool | int | float | str) -> str | None:
    if kind == "bool":
        return None if isinstance(value, bool) else f"must be a boolean, got {value!r}"
    if kind == "category":
        return None if isinstance(value, str) else f"must be a string category, got {value!r}"
    if isinstance(value, bool) or not isinstance(value, int | float):
        return f"must be a real number, got {value!r}"
    if isinstance(value, int) and not _fits_float(value):
        return _too_large(value)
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
    for name, covariate in row.covariates.items():
        kind = spec.covariates.get(name)
        message = None if kind is None else _covariate_error(kind, covariate)
        if message:
            errors.append(RowError((*base, "covariates", name), message, "value_error"))
    for measure_name, measure in spec.measures.items():
        trials = row.measures.get(measure.trials) if measure.trials else None
        if measure.trials and _too_few_trials(trials):
            errors.append(
                RowError(
                    (*base, "measures", measure.trials),
                    f"trials of {measure_name!r} must be positive",
                    "value_error",
                )
            )
    return errors


def canonical_row(spec: ExperimentSpec, row: ResultRow) -> CanonicalRow:
    """The stored form of a valid row: reals as floats, counts as ints, keys sorted.

    -0.0 is stored as 0.0 (``+ 0.0`` changes no other float): they are one value, so a
    re-post with either is a duplicate of the other.
    """
    measures = {
        name: (int(value) if spec.measures[name].type == "count" else float(value) + 0.0)
        for name, value in row.measures.items()
    }
    covariates = {
        name: (float(value) + 0.0 if spec.covariates[name] == "real" else value)
        for name, value in row.covariates.items()
    }
    values = tuple(row.unit[key] for key in spec.unit_keys)
    return CanonicalRow(
        unit_key=encode_unit_key(values),
        replicate=replicate_text(row.replicate),
        measures=canonical_json(measures),
        covariates=canonical_json(covariates),
        unit_values=values,
        unit_keys=tuple(spec.unit_keys),
    )


def validate_batch(
    spec: ExperimentSpec, rows: Sequence[ResultRow]
) -> tuple[list[CanonicalRow], list[RowError]]:
    """Validate parsed rows one by one: the canonical rows of the valid ones, and all errors.

    This is the reference path (``prepare_batch`` takes a faster one when it can); it
    does not check covariate agreement across rows, which ``prepare_batch`` adds.
    """
    errors: list[RowError] = []
    canonical: list[CanonicalRow] = []
    for index, row in enumerate(rows):
        row_errors = validate_row(spec, row, index)
        errors += row_errors
        if not row_errors:
            canonical.append(canonical_row(spec, row))
    return canonical, errors
