"""The ingest fast path: one pass per raw JSON row that checks and serialises it."""

from __future__ import annotations

import json
import math
import re

from schemas import NAME_PATTERN, ExperimentSpec, ProducerInfo, ResultRow, canonical_json

from .canonical import CanonicalRow, ProducerKey, replicate_text

#: Strings that ``json.dumps`` writes as themselves in quotes: printable ASCII but " and \\.
_PLAIN = re.compile(r"[ !#-\[\]-~]*")


_ROW_FIELDS = frozenset(ResultRow.model_fields)
_PRODUCER_FIELDS = frozenset(ProducerInfo.model_fields)
_NAME_RE = re.compile(NAME_PATTERN)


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
