"""Client-side commands: ``gate produce`` and ``gate import`` (they talk HTTP only)."""

from __future__ import annotations

import argparse
import csv
import os
from pathlib import Path
from typing import Any

from producers.base import UnknownPlan
from producers.client import GateClient, ServiceError, ServiceRefused
from producers.registry import UnknownProducer
from schemas import ExperimentSpec, ProducerInfo, ResultRow


class ClientCommandError(Exception):
    """One line for the user; the CLI exits non-zero."""


def add_connection_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--url", default=os.environ.get("GATE_URL"), help="the service (default: $GATE_URL)"
    )
    parser.add_argument(
        "--token", default=os.environ.get("GATE_TOKEN"), help="bearer token (default: $GATE_TOKEN)"
    )


def connect(args: argparse.Namespace, *, retries: int = 5) -> GateClient:
    if not args.url:
        raise ClientCommandError("no service URL: pass --url or set GATE_URL")
    return GateClient(args.url, args.token, retries=retries)


def produce(args: argparse.Namespace) -> int:
    from producers.runner import run_producer

    with connect(args, retries=args.retries) as client:
        try:
            summary = run_producer(
                args.name,
                args.plan,
                client,
                workers=args.workers,
                batch_rows=args.batch_rows,
                progress=not args.quiet,
            )
        except (UnknownProducer, UnknownPlan, ServiceError, ServiceRefused) as exc:
            raise ClientCommandError(str(exc).strip("'\"")) from exc
    print(summary.line())
    return 0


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
        raise ClientCommandError(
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
            raise ClientCommandError(f"{path}: missing columns {missing}")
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
        raise ClientCommandError(f"{path}: no such file")
    with connect(args) as client:
        try:
            info = client.get(f"/experiments/{args.experiment}", "reading the experiment")
            spec = ExperimentSpec.model_validate(info["spec"])
            rows = read_csv_rows(path, spec)
            inserted = duplicates = 0
            for start in range(0, len(rows), args.batch_rows):
                answer = client.post_results(spec.name, rows[start : start + args.batch_rows])
                inserted += answer.inserted
                duplicates += answer.duplicates
        except (ServiceError, ServiceRefused) as exc:
            raise ClientCommandError(str(exc)) from exc
    print(f"{path}: {len(rows)} rows to {spec.name}: {inserted} inserted, {duplicates} duplicates")
    return 0


def register_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("produce", help="run a producer's plan against a service")
    p.add_argument("name", help="a producer of the gate.producers entry-point group")
    p.add_argument("--plan", required=True, help="a plan name or a plan file")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="0 runs inline")
    p.add_argument("--batch-rows", type=int, default=1000)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--retries", type=int, default=5, help="per request, with backoff")
    add_connection_args(p)
    p.set_defaults(handler=produce)

    i = sub.add_parser("import", help="load a CSV of rows through the service's validation")
    i.add_argument("file")
    i.add_argument("--experiment", required=True)
    i.add_argument("--batch-rows", type=int, default=5000)
    add_connection_args(i)
    i.set_defaults(handler=import_csv)

    from .check import register_command

    register_command(sub)
