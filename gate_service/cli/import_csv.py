"""``gate import``: load a CSV of rows through the service's validation (HTTP only)."""

from __future__ import annotations

import argparse
import csv
from pathlib import Path
from typing import Any

from schemas import ExperimentSpec, ProducerInfo, ResultRow

from .connection import add_connection_args, connect
from .errors import CommandError


def _typed(kind: str, text: str, column: str, line: int) -> Any:
    try:
        if kind == "count":
            return int(text)
        if kind in ("real", "proportion"):
            return float(text)
        if kind == "bool":
            if text.lower() in ("true", "1"):
                return True
            if text.lower() in ("false", "0"):
                return False
            raise ValueError(text)
        return text
    except ValueError:
        raise CommandError(
            f"line {line}, column {column!r}: {text!r} is not a valid {kind}"
        ) from None


def read_csv_rows(path: Path, spec: ExperimentSpec) -> list[ResultRow]:
    """Rows of a CSV as written by ``GET .../results?format=csv`` (provenance columns optional)."""
    with path.open(newline="") as handle:
        reader = csv.DictReader(handle)
        columns = set(reader.fieldnames or ())
        needed = set(spec.unit_keys) | set(spec.measures) | set(spec.covariates)
        if spec.replicate_key:
            needed.add(spec.replicate_key)
        missing = sorted(needed - columns)
        if missing:
            raise CommandError(f"{path}: missing columns {missing}")
        rows = []
        for line, record in enumerate(reader, start=2):
            producer = None
            if record.get("producer_name"):
                producer = ProducerInfo(
                    name=record["producer_name"],
                    version=record.get("producer_version") or "unknown",
                    run_id=record.get("run_id") or f"import-{path.name}",
                )
            replicate: int | str | None = None
            if spec.replicate_key:
                text = record[spec.replicate_key]
                replicate = int(text) if text.lstrip("-").isdigit() else text
            rows.append(
                ResultRow(
                    unit={k: record[k] for k in spec.unit_keys},
                    replicate=replicate,
                    measures={
                        m: _typed(s.type, record[m], m, line) for m, s in spec.measures.items()
                    },
                    covariates={
                        c: _typed(kind, record[c], c, line) for c, kind in spec.covariates.items()
                    },
                    producer=producer,
                )
            )
    return rows


def import_csv(args: argparse.Namespace) -> int:
    path = Path(args.file)
    if not path.is_file():
        raise CommandError(f"{path}: no such file")
    # a refusal (404, 422) or a lost service is exit 2, via main
    with connect(args) as client:
        info = client.get(f"/experiments/{args.experiment}", "reading the experiment")
        spec = ExperimentSpec.model_validate(info["spec"])
        rows = read_csv_rows(path, spec)
        inserted = duplicates = 0
        for start in range(0, len(rows), args.batch_rows):
            answer = client.post_results(spec.name, rows[start : start + args.batch_rows])
            inserted += answer.inserted
            duplicates += answer.duplicates
    print(f"{path}: {len(rows)} rows to {spec.name}: {inserted} inserted, {duplicates} duplicates")
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("import", help="load a CSV of rows through the service's validation")
    p.add_argument("file")
    p.add_argument("--experiment", required=True)
    p.add_argument("--batch-rows", type=int, default=5000)
    add_connection_args(p)
    p.set_defaults(handler=import_csv)
