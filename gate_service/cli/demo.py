"""``gate demo``: the main job on the embedded default (SQLite, local executor).

Starts the service on a temporary SQLite file and, over the real HTTP API, either
runs the embodiment producer's ``smoke`` plan (real MuJoCo simulation, behaviour
cloning, transfer) or, with ``--data DIR``, loads the committed full results; then
posts the paper's headline claims (``claims/paper.yaml`` beside this module, shipped
in the wheel; ``--claims FILE`` for others) and prints the verdicts.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path
from typing import Any

from producers.client import GateClient
from schemas import Entity

from ..settings import Settings
from .check import judged, line, load_claims
from .import_csv import read_csv_rows

CLAIMS_FILE = Path(__file__).resolve().parent / "claims" / "paper.yaml"
EXPERIMENTS = ("embodiment.expert.v1", "embodiment.pairwise.v1", "embodiment.loo.v1")


def load_data(client: GateClient, data: Path) -> None:
    """Register the experiments and entities, then import every committed CSV."""
    from producers.embodiment.producer import EXPERIMENTS as SPECS

    for spec in SPECS:
        client.register_experiment(spec)
    entities = json.loads((data / "entities.morphology.json").read_text())
    for entity in entities:
        client.put_entity(Entity.model_validate(entity))
    for spec in SPECS:
        path = data / f"{spec.name}.csv"
        if not path.is_file():
            continue
        rows = read_csv_rows(path, spec)
        for start in range(0, len(rows), 5000):
            client.post_results(spec.name, rows[start : start + 5000])
        print(f"imported {len(rows)} rows of {spec.name} from {path}")


def _produce(client: GateClient) -> None:
    from producers.runner import run_producer

    summary = run_producer("embodiment", "smoke", client, workers=max(1, os.cpu_count() or 1))
    print(summary.line())


def _claims(
    client: GateClient, claims: list[dict[str, Any]], *, check_expect: bool
) -> list[dict[str, Any]]:
    verdicts = []
    for claim in claims:
        verdict = client.post("/claims", f"claim {claim['name']}", claim)
        verdicts.append(verdict)
        ok = judged(verdict) == (claim.get("expect") or "pass") if check_expect else None
        print(line(verdict, ok))
        print(f"     {verdict['reason']}")
    return verdicts


def run_demo(data: str | None = None, claims_file: Path = CLAIMS_FILE) -> int:
    from ..server import BackgroundServer, prepare_database

    started = time.monotonic()
    claims = load_claims(claims_file)
    if data is None:
        # the smoke plan is far too small for 10,000-draw intervals to matter; keep it quick
        claims = [{**c, "n_boot": min(int(c.get("n_boot", 10_000)), 2_000)} for c in claims]
    with tempfile.TemporaryDirectory(prefix="gate-demo-") as tmp:
        settings = Settings(database_url=f"sqlite:///{Path(tmp) / 'gate.db'}")
        database = prepare_database(settings, migrate=True)
        with BackgroundServer(settings, database) as server, GateClient(server.url) as client:
            print(f"gate demo: service on {server.url} (SQLite {tmp}/gate.db)")
            if data is None:
                _produce(client)
            else:
                load_data(client, Path(data))
            for experiment in EXPERIMENTS:
                try:
                    table = client.units(experiment)
                except Exception:  # an experiment the data do not hold
                    continue
                print(f"{experiment}: {table['n_units']} units from {table['n_rows']} rows")
            print(f"claims from {claims_file}: verdict, estimate, CI, strongest baseline")
            # the expectations are those of the full data; the smoke plan only shows the path
            verdicts = _claims(client, claims, check_expect=data is not None)
        database.dispose()
    summary: dict[str, int] = {}
    for verdict in verdicts:
        summary[verdict["verdict"]] = summary.get(verdict["verdict"], 0) + 1
    print(f"gate demo: {summary} in {time.monotonic() - started:.0f} s")
    return 0


def demo(args: argparse.Namespace) -> int:
    claims = Path(args.claims) if args.claims else CLAIMS_FILE
    return run_demo(data=args.data, claims_file=claims)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("demo", help="the main job on the embedded default (SQLite, local)")
    p.add_argument("--data", default=None, help="a folder of committed result CSVs")
    p.add_argument(
        "--claims",
        default=None,
        metavar="FILE",
        help="a claim file (default: the paper's claims, shipped with the package)",
    )
    p.set_defaults(handler=demo)
