"""Result rows and batches (DESIGN §4), and the per-experiment row validator."""

from __future__ import annotations

import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated, Any

from pydantic import Field, StrictBool, StrictFloat, StrictInt, StringConstraints, ValidationError

from ._base import NAME_PATTERN, Name, WireModel
from .experiments import ExperimentSpec

MAX_BATCH_ROWS = 10_000

KeyValue = Annotated[str, StringConstraints(min_length=1, max_length=256)]
MeasureValue = StrictInt | StrictFloat
CovariateValue = (
    StrictBool | StrictInt | StrictFloat | Annotated[str, StringConstraints(max_length=256)]
)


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
    for name, covariate in row.covariates.items():
        kind = spec.covariates.get(name)
        message = None if kind is None else _covariate_error(kind, covariate)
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


#: Strings that ``json.dumps`` writes as themselves in quotes: printable ASCII but " and \\.
_PLAIN = re.compile(r"[ !#-\[\]-~]*")


_ROW_FIELDS = frozenset(ResultRow.model_fields)
_PRODUCER_FIELDS = frozenset(ProducerInfo.model_fields)
_NAME_RE = re.compile(NAME_PATTERN)
ProducerKey = tuple[str, str, str] | None


def _short_str(value: object, longest: int) -> bool:
    return type(value) is str and 0 < len(value) <= longest


def _producer_key(producer: object) -> ProducerKey | bool:
    """The producer as a key, None when absent, False when it is not a valid ProducerInfo."""
    if producer is None:
        return None
    if type(producer) is not dict or producer.keys() != _PRODUCER_FIELDS:
        return False
    name, version, run_id = producer["name"], producer["version"], producer["run_id"]
    if not (
        type(name) is str
        and _NAME_RE.match(name)
        and _short_str(version, 64)
        and _short_str(run_id, 128)
    ):
        return False
    return (name, version, run_id)


class RowCanonicaliser:
    """A per-experiment fast path: one pass per raw JSON row that checks and serialises.

    It accepts a row only when both the wire model (``ResultRow``) and the experiment
    would (names of declared keys already match NAME_PATTERN, so they need no escaping
    either), and then produces exactly what ``validate_row`` + ``canonical_row`` give; a
    test holds the two paths equal. Anything it does not accept goes through pydantic
    and ``validate_row`` for located error messages.
    """

    def __init__(self, spec: ExperimentSpec) -> None:
        self.spec = spec
        self.unit_keys = spec.unit_keys
        self.unit_key_set = set(spec.unit_keys)
        self.measure_names = sorted(spec.measures)
        self.measure_set = set(spec.measures)
        self.measure_kinds = [spec.measures[n].type for n in self.measure_names]
        self.trials = {m.trials for m in spec.measures.values() if m.trials}
        self.covariate_names = sorted(spec.covariates)
        self.covariate_set = set(spec.covariates)
        self.covariate_kinds = [spec.covariates[n] for n in self.covariate_names]
        self.wants_replicate = spec.replicate_key is not None
        self.measure_plan = list(zip(self.measure_names, self.measure_kinds, strict=True))
        # '%d' for counts, '%r' (= float repr, what json.dumps writes) for the rest
        self.measure_template = (
            "{"
            + ",".join(
                f'"{name}":' + ("%d" if kind == "count" else "%r")
                for name, kind in self.measure_plan
            )
            + "}"
        )

    def _measures(self, measures: dict[str, object]) -> str | None:
        values: list[object] = []
        for name, kind in self.measure_plan:
            value = measures[name]
            kind_of = type(value)
            if kind == "count":
                if kind_of is not int or value < 0 or (value == 0 and name in self.trials):  # type: ignore[operator]
                    return None
                values.append(value)
                continue
            if kind_of is not float and kind_of is not int:
                return None
            number = float(value)  # type: ignore[arg-type]
            if not math.isfinite(number) or (kind == "proportion" and not 0.0 <= number <= 1.0):
                return None
            values.append(number)
        return self.measure_template % tuple(values)

    def _covariates(self, covariates: dict[str, object]) -> str | None:
        parts = []
        for name, kind in zip(self.covariate_names, self.covariate_kinds, strict=True):
            value = covariates[name]
            if kind == "bool":
                if type(value) is not bool:
                    return None
                parts.append(f'"{name}":{"true" if value else "false"}')
            elif kind == "category":
                if type(value) is not str or len(value) > 256:
                    return None
                parts.append(f'"{name}":{json.dumps(value)}')
            else:
                if type(value) is not float and type(value) is not int:
                    return None
                number = float(value)
                if not math.isfinite(number):
                    return None
                parts.append(f'"{name}":{number!r}')
        return "{" + ",".join(parts) + "}"

    def one(self, row: object) -> tuple[CanonicalRow, ProducerKey] | None:
        """The canonical row and its producer, or None when the row is not valid."""
        if type(row) is not dict or not row.keys() <= _ROW_FIELDS:
            return None
        unit, measures = row.get("unit"), row.get("measures")
        covariates = row.get("covariates", {})
        replicate = row.get("replicate")
        if (
            type(unit) is not dict
            or type(measures) is not dict
            or type(covariates) is not dict
            or unit.keys() != self.unit_key_set
            or measures.keys() != self.measure_set
            or covariates.keys() != self.covariate_set
            or (replicate is None) == self.wants_replicate
        ):
            return None
        if replicate is not None and type(replicate) is not int and not _short_str(replicate, 256):
            return None
        values = [unit[key] for key in self.unit_keys]
        plain = True
        for value in values:
            if type(value) is not str or not 0 < len(value) <= 256:
                return None
            plain = plain and _PLAIN.fullmatch(value) is not None
        producer = _producer_key(row.get("producer"))
        measures_text = self._measures(measures)
        covariates_text = self._covariates(covariates) if self.covariate_names else "{}"
        if producer is False or measures_text is None or covariates_text is None:
            return None
        unit_key = '["' + '","'.join(values) + '"]' if plain else canonical_json(values)
        canonical = CanonicalRow(
            unit_key=unit_key,
            replicate=replicate_text(replicate),  # type: ignore[arg-type]
            measures=measures_text,
            covariates=covariates_text,
            unit=dict(zip(self.unit_keys, values, strict=True)),
        )
        return canonical, producer  # type: ignore[return-value]


@dataclass(frozen=True)
class PreparedBatch:
    """A batch that passed every check: canonical rows and each row's producer."""

    rows: list[CanonicalRow]
    producers: list[ProducerKey]


class BatchRejected(ValueError):
    """A batch that fails the wire model or its experiment; ``errors`` are located details."""

    def __init__(self, errors: list[dict[str, Any]], *, too_many_rows: bool = False) -> None:
        super().__init__(f"{len(errors)} error(s) in the batch")
        self.errors = errors
        self.too_many_rows = too_many_rows


def _covariate_agreement(rows: Sequence[CanonicalRow]) -> list[RowError]:
    errors = []
    first: dict[str, tuple[int, str]] = {}
    for index, row in enumerate(rows):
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
    return errors


def _fast(spec: ExperimentSpec, data: object) -> PreparedBatch | None:
    if type(data) is not dict or data.keys() != {"rows"}:
        return None
    rows = data["rows"]
    if type(rows) is not list or not 0 < len(rows) <= MAX_BATCH_ROWS:
        return None
    fast = RowCanonicaliser(spec)
    canonical, producers = [], []
    for row in rows:
        done = fast.one(row)
        if done is None:
            return None
        canonical.append(done[0])
        producers.append(done[1])
    return PreparedBatch(canonical, producers)


def _body_errors(errors: Sequence[RowError]) -> list[dict[str, Any]]:
    return [{**e.as_detail(), "loc": ["body", *e.loc]} for e in errors]


def prepare_batch(spec: ExperimentSpec, body: bytes | str | ResultBatch) -> PreparedBatch:
    """Check a raw JSON batch (or a parsed one) against the wire model and its experiment.

    Raises ``BatchRejected`` with every located error; nothing about the batch is partial.
    """
    prepared = None
    if not isinstance(body, ResultBatch):
        try:
            prepared = _fast(spec, json.loads(body))
        except ValueError:
            prepared = None
    if prepared is None:
        if isinstance(body, ResultBatch):
            batch = body
        else:
            try:
                batch = ResultBatch.model_validate_json(body)
            except ValidationError as exc:
                details = exc.errors(include_url=False, include_context=False, include_input=False)
                too_many = any(e["type"] == "too_long" and e["loc"] == ("rows",) for e in details)
                raise BatchRejected(
                    [{**e, "loc": ["body", *e["loc"]]} for e in details], too_many_rows=too_many
                ) from exc
        canonical, errors = validate_batch(spec, batch.rows)
        if errors:
            raise BatchRejected(_body_errors(errors))
        producers: list[ProducerKey] = [
            None if r.producer is None else (r.producer.name, r.producer.version, r.producer.run_id)
            for r in batch.rows
        ]
        prepared = PreparedBatch(canonical, producers)
    errors = _covariate_agreement(prepared.rows)
    if errors:
        raise BatchRejected(_body_errors(errors))
    return prepared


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
