"""The ingest fast path: a compiled decoder per experiment, then one short step per row.

``BatchDecoder(spec).decode(body)`` parses and checks a raw JSON batch in C (msgspec,
with a struct type built from the experiment: exactly its unit keys, measures and
covariates, each with the type and bounds ``schemas`` declares, generated from those
declarations by ``wire_types``), then turns every row into its canonical text
with a few string operations. It accepts a batch only when both the wire model
(``ResultBatch``) and the experiment would, and then gives exactly what
``validate_row`` + ``canonical_row`` give; tests hold the two paths equal. Anything it
does not accept (``None``) goes through pydantic and ``validate_row`` for located errors.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from functools import partial
from itertools import repeat
from operator import add, attrgetter
from threading import Lock
from typing import Annotated, Any, Union, get_args

import msgspec
from msgspec import Meta
from msgspec.structs import astuple

from schemas import (
    ExperimentSpec,
    ProducerInfo,
    ResultBatch,
    ResultRow,
    canonical_json,
    encode_unit_key,
)
from schemas.jsonbody import may_hold_long_integer
from schemas.results import COVARIATE_VALUES, MEASURE_VALUES, TRIALS_VALUE

from .canonical import CanonicalRow, ProducerKey, replicate_text
from .wire_types import constraints, field_patterns, model_struct, msgspec_type

#: Strings that ``json.dumps`` writes as themselves in quotes: printable ASCII but " and \\.
_PLAIN = re.compile(r"[ !#-\[\]-~]*")


def _value_annotation(container: Any) -> Any:
    """The value type of a ``dict[K, V]`` field's annotation (``V``)."""
    return get_args(container)[1]


def _required(optional: Any) -> Any:
    """``X | None`` without its None: the type of a field the experiment requires."""
    return Union[tuple(a for a in get_args(optional) if a is not type(None))]  # noqa: UP007


#: Every wire type below is generated from the pydantic declarations (``wire_types``).
_KeyValue = msgspec_type(_value_annotation(ResultRow.model_fields["unit"].annotation))
_Replicate = msgspec_type(_required(ResultRow.model_fields["replicate"].annotation))
#: The least value an integer literal of 19 digits reads as (JSON has no leading zeros).
_LONG_LITERAL = 1e18
_JSON_BOOL = ("false", "true")
#: A key's closing quote, then white space before its colon (see `_keys_counted`).
_SPACED_KEY = re.compile(rb'"[ \t\n\r]+:')


# gc=False: instances hold only strings, numbers and other such structs (no cycles), so the
# collector need not track the ~5 objects a row decodes into (it cost about a third).
# The name's pattern is checked once per distinct producer after decoding (`_names_valid`),
# not by msgspec once per row: a batch has one producer or a few, and the per-row regex
# cost a third of the decode.
_Producer = model_struct(ProducerInfo, "Producer")
(_NAME,) = field_patterns(ProducerInfo)["name"]
#: the batch's own bounds (1 to MAX_BATCH_ROWS rows)
_ROWS_META = Meta(**constraints(ResultBatch.model_fields["rows"].metadata))


_producer_key = attrgetter("name", "version", "run_id")
_producer_name = attrgetter("name")
_NAME_MATCH = re.compile(_NAME).match


def _names_valid(producers: list[Any]) -> bool:
    """Whether every producer's name matches NAME_PATTERN (each distinct one checked once;
    ``producers`` are the decoded structs, None for a row without one)."""
    names = set(map(_producer_name, filter(None, producers)))
    return all(_NAME_MATCH(name) is not None for name in names)


def _struct(name: str, fields: list[tuple[str, Any]]) -> Any:
    """A struct with exactly these JSON keys (stored as f0, f1, ...: keys need not be identifiers)."""
    attrs = [f"f{i}" for i in range(len(fields))]
    return msgspec.defstruct(
        name,
        [(attr, kind) for attr, (_, kind) in zip(attrs, fields, strict=True)],
        rename={attr: key for attr, (key, _) in zip(attrs, fields, strict=True)},
        forbid_unknown_fields=True,
        gc=False,
    )


def _template(names: list[str], kinds: list[str]) -> str:
    """``json.dumps`` of a sorted dict as a %-template: ``%d`` for ints, ``%r`` (float repr),
    ``%s`` for what is already JSON text (booleans, quoted strings)."""
    parts = [
        f'"{n}":' + ("%d" if k == "count" else "%s" if k in ("bool", "category") else "%r")
        for n, k in zip(names, kinds, strict=True)
    ]
    return "{" + ",".join(parts) + "}"


class BatchDecoder:
    """The compiled fast path of one experiment (build once, use from any thread)."""

    def __init__(self, spec: ExperimentSpec) -> None:
        self.unit_keys = tuple(spec.unit_keys)
        trials = spec.trials_measures()
        measure_names = sorted(spec.measures)
        measure_kinds: list[str] = [spec.measures[n].type for n in measure_names]
        covariate_names = sorted(spec.covariates)
        covariate_kinds: list[str] = [spec.covariates[n] for n in covariate_names]
        unit = _struct("Unit", [(k, _KeyValue) for k in self.unit_keys])
        # the value types are generated when the decoder is built (once per experiment), so
        # they follow the declarations of ``schemas.results`` as they are then
        measures = _struct(
            "Measures",
            [
                (n, msgspec_type(TRIALS_VALUE if n in trials else MEASURE_VALUES[k]))
                for n, k in zip(measure_names, measure_kinds, strict=True)
            ],
        )
        covariates = _struct(
            "Covariates",
            [
                (n, msgspec_type(COVARIATE_VALUES[k]))
                for n, k in zip(covariate_names, covariate_kinds, strict=True)
            ],
        )
        # msgspec wants every required field before the optional ones (a defaulted field
        # followed by a required one is a TypeError), so the two are listed apart; the
        # order is only the struct's, the JSON object's keys may come in any order.
        fields: list[Any] = [("unit", unit), ("measures", measures)]
        optional: list[Any] = []
        if spec.replicate_key is not None:
            fields.append(("replicate", _Replicate))
        else:
            optional.append(("replicate", None, None))
        if covariate_names:
            fields.append(("covariates", covariates))
        else:
            optional.append(("covariates", covariates, msgspec.field(default_factory=covariates)))
        optional.append(("producer", _Producer | None, None))
        fields.extend(optional)
        row = msgspec.defstruct("Row", fields, forbid_unknown_fields=True, gc=False)
        batch = msgspec.defstruct(
            "Batch",
            [("rows", Annotated[list[row], _ROWS_META])],  # type: ignore[valid-type]
            forbid_unknown_fields=True,
        )
        self._decoder: msgspec.json.Decoder[Any] = msgspec.json.Decoder(batch)
        n_units, n_measures, n_covariates = (
            len(self.unit_keys),
            len(measure_names),
            len(covariate_names),
        )
        # one C getter per column, for the %-format way (see _ObjectTexts)
        self._measure_columns = [attrgetter(f"measures.f{i}") for i in range(n_measures)]
        self._covariate_columns = [attrgetter(f"covariates.f{i}") for i in range(n_covariates)]
        self._unit_template = "[" + ",".join(['"%s"'] * n_units) + "]"
        self._measure_template = _template(measure_names, measure_kinds)
        self._covariate_template = _template(covariate_names, covariate_kinds)
        self._measure_kinds = measure_kinds
        self._covariate_kinds = covariate_kinds
        self._covariates_numeric = "category" not in covariate_kinds
        self._encoded_measures = _ObjectTexts(measure_names, measure_kinds)
        self._encoded_covariates = _ObjectTexts(covariate_names, covariate_kinds)
        self._wants_replicate = spec.replicate_key is not None
        # unit, measures (and a required replicate) and their keys: present in every row
        self._keys_per_row = 2 + n_units + n_measures + self._wants_replicate

    def decode(self, body: bytes | str) -> tuple[list[CanonicalRow], list[ProducerKey]] | None:
        """The canonical rows and their producers, or None when the batch is not valid.

        The work is done a column at a time with ``map`` over C callables (str.__mod__,
        tuple.__new__, msgspec's encoder), so no Python code runs once per row.
        """
        raw = body.encode("utf-8", "surrogatepass") if isinstance(body, str) else body
        # An integer literal of 19 digits or more (outside 64 bits, which the service
        # refuses, or not) reads as a float in a real field here: a value of 1e18 or more.
        # A batch with one goes the slow way, whose guard compares its integers with the
        # range; every other numeric field is bounded by the decoder. The objects' msgspec
        # texts (`_ObjectTexts`) are only taken without an exponent, so all below 1e16;
        # the %-formatted ones look for such a literal where a real column reaches 1e18
        # (`_formatted`): the body's scan, skipped for the usual batch.
        counted = raw
        if b"\\" in raw:
            if b"\\u0000" in raw:  # NUL (refused): the slow way locates it
                return None
            # without escaped backslashes and quotes no string holds a quote, as
            # `_keys_counted` needs (what is removed is inside strings only)
            counted = raw.replace(b"\\\\", b"").replace(b'\\"', b"")
        try:
            batch = self._decoder.decode(raw)
        except (msgspec.ValidationError, msgspec.DecodeError):
            return None
        rows = batch.rows
        n = len(rows)
        producer_column = list(map(_producer_of, rows))
        if not self._keys_counted(counted, n, producer_column.count(None)):
            return None
        unit_rows = list(map(astuple, map(_unit_of, rows)))
        if _PLAIN.fullmatch("".join(map("".join, unit_rows))):
            unit_keys = list(map(self._unit_template.__mod__, unit_rows))
        else:
            unit_keys = [encode_unit_key(unit) for unit in unit_rows]
        measures_text = self._encoded_measures(list(map(_measures_of, rows)))
        if measures_text is None:
            measures_text = self._formatted(
                rows, self._measure_template, self._measure_columns, self._measure_kinds, raw
            )
            if measures_text is None:
                return None
        covariates_text: list[str] | None = None
        if not self._covariate_kinds:
            covariates_text = ["{}"] * n
        else:
            if self._covariates_numeric:
                covariates_text = self._encoded_covariates(list(map(_covariates_of, rows)))
            if covariates_text is None:
                covariates_text = self._formatted(
                    rows,
                    self._covariate_template,
                    self._covariate_columns,
                    self._covariate_kinds,
                    raw,
                )
                if covariates_text is None:
                    return None
        if self._wants_replicate:
            replicates = _replicate_texts(tuple(map(_replicate_of, rows)))
        else:
            replicates = [""] * n
        canonical = list(
            map(
                partial(tuple.__new__, CanonicalRow),
                zip(
                    unit_keys,
                    replicates,
                    measures_text,
                    covariates_text,
                    unit_rows,
                    repeat(self.unit_keys),
                    strict=False,  # repeat() is endless
                ),
            )
        )
        if None in producer_column:
            producers = [None if p is None else _producer_key(p) for p in producer_column]
        else:
            producers = list(map(_producer_key, producer_column))
        if not _names_valid(producer_column):
            return None
        return canonical, producers

    def _keys_counted(self, raw: bytes, n: int, no_producer: int) -> bool:
        """Whether the body holds exactly the keys its decoded rows account for, so that no
        object repeated a key (msgspec, like ``json``, keeps the last of a repeated key).
        ``raw`` is the body without its escaped backslashes and quotes.

        The decoded rows need at least ``expected`` keys (the optional fields counted where
        present: a null replicate or producer by ``":null``, an empty covariates object of
        an experiment without covariates by its own text), and every key is followed by a
        colon: as many colons as that, and no key repeats. Otherwise (a string holds a
        colon) the keys are counted as the ``":`` that end them: no string holds a quote
        now, so each ends a key, and a key with a space before its colon
        (which that misses) sends the batch the slow way.
        """
        expected = 1 + n * self._keys_per_row
        if self._covariate_kinds:
            expected += n * (1 + len(self._covariate_kinds))
        else:
            expected += raw.count(b'"covariates":{}') + raw.count(b'"covariates": {}')
        expected += 4 * (n - no_producer)
        expected += raw.count(b'":null') + raw.count(b'": null')
        if raw.count(b":") == expected:
            return True
        return raw.count(b'":') == expected and _SPACED_KEY.search(raw) is None

    @staticmethod
    def _formatted(
        rows: list[Any], template: str, getters: list[attrgetter[Any]], kinds: list[str], raw: bytes
    ) -> list[str] | None:
        """Each row's object by %-formatting (float repr, as ``json.dumps`` writes floats),
        or None where a real value may come from a long integer literal (see `decode`)."""
        texts = []
        for getter, kind in zip(getters, kinds, strict=True):
            column = tuple(map(getter, rows))
            if (
                kind == "real"
                and max(map(abs, column)) >= _LONG_LITERAL
                and may_hold_long_integer(raw)
            ):
                return None
            texts.append(_text_column(column, kind))
        return list(map(template.__mod__, zip(*texts, strict=True)))


_unit_of = attrgetter("unit")
_measures_of = attrgetter("measures")
_covariates_of = attrgetter("covariates")
_replicate_of = attrgetter("replicate")
_producer_of = attrgetter("producer")
_encode = msgspec.json.Encoder().encode


class _ObjectTexts:
    """Each row's object text from one msgspec encode of all rows' structs of numbers/bools.

    msgspec and Python's float repr (which ``json.dumps`` writes) both give the shortest
    round-trip digits; they differ only in an exponent (msgspec 1e16, repr 1e+16), in the
    fixed form below 1e-4 (msgspec 0.00001, repr 1e-05), and -0.0 is stored as 0.0. A
    batch whose text holds any of those goes the %-format way instead; tests hold the two
    ways equal. Every row has the same keys, so an exponent shows as more ``e`` than the
    keys and booleans hold; no string is inside, so ``},{`` only ever separates rows.
    """

    def __init__(self, names: list[str], kinds: list[str]) -> None:
        # the keys' e, and one in each true or false
        self.e_per_row = sum(name.count("e") for name in names) + kinds.count("bool")
        # a key that holds a telltale text itself would always look suspect: never use it
        self.usable = not any("0.0000" in n or "-0.0" in n for n in names)

    def __call__(self, structs: list[Any]) -> list[str] | None:
        if not self.usable:
            return None
        try:
            text = _encode(structs).decode()
        except (OverflowError, ValueError, TypeError):
            return None
        n = len(structs)
        if (
            text.count("e") != n * self.e_per_row
            or "0.0000" in text
            or "-0.0," in text
            or "-0.0}" in text
        ):
            return None
        pieces = text[2:-2].split("},{")
        return list(map("{%s}".__mod__, pieces)) if len(pieces) == n else None


def _zeroed(column: tuple[float, ...]) -> tuple[float, ...]:
    """-0.0 and 0.0 are one value: x + 0.0 is x for every float but -0.0, which becomes 0.0."""
    return tuple(map(add, column, repeat(0.0))) if 0.0 in column else column


def _text_column(column: tuple[Any, ...], kind: str) -> Sequence[Any]:
    """One measure's or covariate's values as its %-template wants them."""
    if kind == "count":
        return column
    if kind == "bool":
        return list(map(_JSON_BOOL.__getitem__, column))
    if kind == "category":
        if _PLAIN.fullmatch("".join(column)):
            return list(map('"%s"'.__mod__, column))
        return list(map(canonical_json, column))
    return _zeroed(column)


def _replicate_texts(column: tuple[int | str, ...]) -> list[str]:
    kinds = set(map(type, column))
    if kinds == {int}:
        return list(map("i:%d".__mod__, column))
    if kinds == {str}:
        return list(map("s:".__add__, column))  # type: ignore[arg-type]
    return [replicate_text(value) for value in column]


_decoders: dict[str, BatchDecoder] = {}
_decoders_lock = Lock()
_MAX_DECODERS = 256


def decoder_for(spec: ExperimentSpec) -> BatchDecoder:
    """The experiment's compiled decoder, built on first use (a few hundred µs) and kept."""
    key = spec.model_dump_json()
    found = _decoders.get(key)
    if found is None:
        found = BatchDecoder(spec)
        with _decoders_lock:
            if len(_decoders) >= _MAX_DECODERS:
                _decoders.pop(next(iter(_decoders)))
            _decoders[key] = found
    return found
