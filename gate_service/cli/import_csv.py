"""``gate import``: load a CSV of rows through the service's validation (HTTP only).

The import is atomic or says what it did:

1. the whole file is read and checked here first: UTF-8 text (a byte-order mark is
   accepted), well-formed CSV (no unterminated quote, no short or long row), the
   columns the experiment needs and no others (``--ignore-columns`` skips unknown ones),
   every cell typed by the experiment's spec, and no key repeated with other values;
2. a file of one batch is then posted as one transaction; a longer file has every
   batch checked by the service with ``?dry_run=true`` (its own validation, against the
   stored rows as well) before the first is posted;
3. should a post still fail after that (a concurrent writer, a lost connection), the
   error line says which batches were stored; re-running is safe, since rows already
   stored count as duplicates.

Any refusal in 1 or 2 is one line, exit 2, and nothing stored. Text cells are read as
``?format=csv`` writes them: one leading ``'`` (the formula neutralisation) is dropped
from every text cell, unless ``--raw`` says the file came from ``?format=csv&raw=true``.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from gate_client import Gate
from producers.client import GateClient, ServiceError, ServiceRefused
from schemas import MAX_BATCH_ROWS, ExperimentSpec, ProducerInfo, ResultRow

from .connection import add_connection_args, connect
from .errors import CommandError, utf8_text
from .experiment_cmd import load_spec, register_file

#: The provenance columns ``?format=csv`` writes after the row's own (all optional here).
PROVENANCE = ("producer_name", "producer_version", "run_id")
#: What ``?format=csv`` prefixes to a neutralised text cell.
QUOTE = "'"
_INTEGER = re.compile(r"-?[0-9]+")


@dataclass(frozen=True)
class Row:
    """A parsed row and the file line it starts on."""

    line: int
    row: ResultRow


def _text_cell(text: str, raw: bool) -> str:
    return text[1:] if not raw and text.startswith(QUOTE) else text


def _typed(kind: str, text: str, column: str, line: int, raw: bool) -> Any:
    try:
        if kind == "count":
            return int(text)
        if kind in ("real", "proportion"):
            value = float(text)
            if not math.isfinite(value):
                raise ValueError(text)
            return value
        if kind == "bool":
            if text.lower() in ("true", "1"):
                return True
            if text.lower() in ("false", "0"):
                return False
            raise ValueError(text)
        return _text_cell(text, raw)
    except ValueError:
        raise CommandError(
            f"line {line}, column {column!r}: {text!r} is not a valid {kind}"
        ) from None


def _replicate(text: str, raw: bool) -> int | str:
    """An integer replicate is written as a number, a text one as (neutralised) text."""
    if not raw and text.startswith(QUOTE):
        return text[1:]
    return int(text) if _INTEGER.fullmatch(text) else text


def _decoded(path: Path) -> str:
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise CommandError(f"{path}: cannot read: {exc.strerror or exc}") from exc
    nul = raw.find(b"\0")
    if nul >= 0:
        raise CommandError(f"{path}: binary data (a NUL byte at offset {nul}), not a CSV file")
    return utf8_text(raw, path, "")


def _records(path: Path, text: str) -> list[tuple[int, list[str]]]:
    """Every CSV record with the line it starts on; blank lines skipped."""
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    records = []
    start = 1
    try:
        for record in reader:
            if record:
                records.append((start, record))
            start = reader.line_num + 1
    except csv.Error as exc:
        raise CommandError(f"{path}: line {start}: malformed CSV: {exc}") from None
    return records


def _columns(
    path: Path, header: list[str], spec: ExperimentSpec, ignore_columns: bool
) -> dict[str, int]:
    repeated = sorted({c for c in header if header.count(c) > 1})
    if repeated:
        raise CommandError(f"{path}: columns repeat in the header: {repeated}")
    needed = list(spec.unit_keys) + list(spec.measures) + list(spec.covariates)
    if spec.replicate_key:
        needed.append(spec.replicate_key)
    missing = sorted(set(needed) - set(header))
    if missing:
        raise CommandError(f"{path}: missing columns {missing}")
    unknown = [c for c in header if c not in set(needed) | set(PROVENANCE)]
    if unknown and not ignore_columns:
        raise CommandError(
            f"{path}: columns {unknown} are not in experiment {spec.name}; "
            "pass --ignore-columns to skip them"
        )
    return {c: i for i, c in enumerate(header)}


def _row(
    path: Path, spec: ExperimentSpec, at: dict[str, int], line: int, cells: list[str], raw: bool
) -> ResultRow:
    def cell(column: str) -> str:
        return cells[at[column]]

    producer = None
    if "producer_name" in at and cell("producer_name"):
        producer = {
            "name": _text_cell(cell("producer_name"), raw),
            "version": _text_cell(cell("producer_version"), raw)
            if "producer_version" in at and cell("producer_version")
            else "unknown",
            "run_id": _text_cell(cell("run_id"), raw)
            if "run_id" in at and cell("run_id")
            else f"import-{path.name}",
        }
    try:
        return ResultRow(
            unit={k: _text_cell(cell(k), raw) for k in spec.unit_keys},
            replicate=_replicate(cell(spec.replicate_key), raw) if spec.replicate_key else None,
            measures={m: _typed(s.type, cell(m), m, line, raw) for m, s in spec.measures.items()},
            covariates={c: _typed(k, cell(c), c, line, raw) for c, k in spec.covariates.items()},
            producer=ProducerInfo.model_validate(producer) if producer is not None else None,
        )
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise CommandError(f"{path}: line {line}: {where}: {first['msg']}") from None


def _check_keys(path: Path, rows: list[Row]) -> None:
    """The same key with other values, or a unit's covariates differing, is refused here:
    in two batches the service would only see it after the first was stored. Values
    compare as numbers, so -0.0 repeats 0.0."""
    seen: dict[tuple[str, str], Row] = {}
    first_of_unit: dict[str, Row] = {}
    for item in rows:
        unit = json.dumps(item.row.unit, sort_keys=True)
        replicate = json.dumps(item.row.replicate)  # 1 and "1" are two replicates
        first = seen.setdefault((unit, replicate), item)
        if (first.row.measures, first.row.covariates) != (
            item.row.measures,
            item.row.covariates,
        ):
            raise CommandError(
                f"{path}: line {item.line}: unit {unit} replicate {replicate} repeats "
                f"line {first.line} with other values"
            )
        before = first_of_unit.setdefault(unit, item)
        if before.row.covariates != item.row.covariates:
            raise CommandError(
                f"{path}: line {item.line}: unit {unit} has other covariates than on "
                f"line {before.line}"
            )


def read_csv_rows(
    path: Path, spec: ExperimentSpec, *, ignore_columns: bool = False, raw: bool = False
) -> list[ResultRow]:
    """Rows of a CSV as written by ``GET .../results?format=csv`` (provenance optional).

    Raises `CommandError` (one line naming the file and line) on anything malformed.
    """
    return [item.row for item in _read(path, spec, ignore_columns=ignore_columns, raw=raw)]


def _read(path: Path, spec: ExperimentSpec, *, ignore_columns: bool, raw: bool) -> list[Row]:
    records = _records(path, _decoded(path))
    if not records:
        raise CommandError(f"{path}: empty file: expected a header line")
    header_line, header = records[0]
    at = _columns(path, header, spec, ignore_columns)
    rows = []
    for line, cells in records[1:]:
        if len(cells) != len(header):
            raise CommandError(
                f"{path}: line {line}: {len(cells)} cells, the header (line {header_line}) "
                f"has {len(header)}"
            )
        rows.append(Row(line, _row(path, spec, at, line, cells, raw)))
    _check_keys(path, rows)
    return rows


def _batches(rows: list[ResultRow], size: int) -> list[list[ResultRow]]:
    return [rows[start : start + size] for start in range(0, len(rows), size)]


def _payload(rows: list[ResultRow]) -> str:
    return '{"rows":[' + ",".join(r.model_dump_json(exclude_none=True) for r in rows) + "]}"


def _dry_run(client: GateClient, spec: ExperimentSpec, batches: list[list[ResultRow]]) -> None:
    """The service's own check of every batch, storing nothing."""
    for number, batch in enumerate(batches, start=1):
        client.request(
            "POST",
            f"/experiments/{spec.name}/results",
            f"checking batch {number} of {len(batches)} ({len(batch)} rows; nothing was stored)",
            content=_payload(batch),
            params={"dry_run": "true"},
            headers={"content-type": "application/json"},
        )


def import_csv(args: argparse.Namespace) -> int:
    path = Path(args.file)
    if not path.is_file():
        raise CommandError(f"{path}: no such file")
    if not 1 <= args.batch_rows <= MAX_BATCH_ROWS:
        raise CommandError(f"--batch-rows must lie in [1, {MAX_BATCH_ROWS}], got {args.batch_rows}")
    # a refusal (404, 422) or a lost service is exit 2, via main
    with connect(args) as client:
        if args.experiment_file is not None:
            print(register_file(Gate(client), args.experiment_file))
            spec = load_spec(args.experiment_file)
        else:
            info = client.get(f"/experiments/{args.experiment}", "reading the experiment")
            spec = ExperimentSpec.model_validate(info["spec"])
        rows = read_csv_rows(path, spec, ignore_columns=args.ignore_columns, raw=args.raw)
        batches = _batches(rows, args.batch_rows)
        if len(batches) > 1:
            _dry_run(client, spec, batches)
        inserted = duplicates = 0
        for number, batch in enumerate(batches, start=1):
            try:
                answer = client.post_results(spec.name, batch)
            except (ServiceRefused, ServiceError) as exc:
                # a refusal stored nothing of its batch; a lost answer may have come after
                # the commit
                this = "nothing" if isinstance(exc, ServiceRefused) else "perhaps all"
                before = (
                    f"batches 1-{number - 1} of {len(batches)} were stored ({inserted} "
                    f"inserted, {duplicates} duplicates), "
                    if number > 1
                    else ""
                )
                stored = f"{before}{this} of batch {number}, nothing after it"
                then = (
                    "fix the rows it names, then run the import again (stored rows count as "
                    "duplicates)"
                    if isinstance(exc, ServiceRefused)
                    else "running the import again is safe (stored rows count as duplicates)"
                )
                raise CommandError(f"{exc}; {stored}; {then}") from exc
            inserted += answer.inserted
            duplicates += answer.duplicates
    print(f"{path}: {len(rows)} rows to {spec.name}: {inserted} inserted, {duplicates} duplicates")
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "import",
        help="load a CSV of rows through the service's validation (all rows or none)",
        description="Check the whole file (and, over several batches, have the service "
        "check every batch) before posting any row.",
    )
    p.add_argument("file")
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--experiment", help="a registered experiment's name")
    which.add_argument(
        "--experiment-file",
        metavar="SPEC",
        help="an experiment spec (YAML or JSON): registered first (a no-op when it already "
        "is), then the rows imported into it",
    )
    p.add_argument(
        "--batch-rows", type=int, default=5000, help=f"rows per post (at most {MAX_BATCH_ROWS})"
    )
    p.add_argument(
        "--ignore-columns",
        action="store_true",
        help="skip columns the experiment does not have (default: they are an error)",
    )
    p.add_argument(
        "--raw",
        action="store_true",
        help="the file is ?format=csv&raw=true: take text cells verbatim (default: drop "
        "the one leading ' the export's formula neutralisation adds)",
    )
    add_connection_args(p)
    p.set_defaults(handler=import_csv)
