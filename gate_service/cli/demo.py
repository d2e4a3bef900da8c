"""``gate demo``: the main job on the embedded default (SQLite, local executor).

Starts the service on a temporary SQLite file and, over the real HTTP API, either
runs the embodiment producer's ``smoke`` plan (real MuJoCo simulation, behaviour
cloning, transfer) or, with ``--data DIR``, loads the committed full results; then
posts the paper's headline claims (``claims/paper.yaml`` beside this module, shipped
in the wheel; ``--claims FILE`` for others) and prints the verdicts and the
dashboard's URL. With ``--serve`` the service then keeps running on the same SQLite
file, on ``--port`` (8000; an ephemeral port when that is busy), until Ctrl-C.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from producers.client import GateClient, ServiceRefused
from schemas import Entity

from ..settings import Settings
from .check import (
    REFUSED_STATUS,
    judged,
    line,
    load_claims,
    posting_order,
    refusal_text,
    refused_line,
)
from .import_csv import read_csv_rows

CLAIMS_FILE = Path(__file__).resolve().parent / "claims" / "paper.yaml"
EXPERIMENTS = (
    "embodiment.expert.v1",
    "embodiment.pairwise.v1",
    "embodiment.loo.v1",
    "embodiment.campaign.v1",
    "embodiment.diversity.v1",
    "embodiment.samebody.v1",
    "embodiment.locomotion.v1",
    "embodiment.locomotion_expert.v1",
    "embodiment.graphpolicy.v1",
)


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
    if summary.signum is not None:  # Ctrl-C stopped the run cleanly: the demo ends there
        raise KeyboardInterrupt


def _claims(
    client: GateClient, claims: list[dict[str, Any]], *, check_expect: bool
) -> list[dict[str, Any]]:
    verdicts = []
    for claim in posting_order(claims):  # a claim's positive control first
        try:
            verdict = client.post("/claims", f"claim {claim['name']}", claim)
        except ServiceRefused as exc:  # a guard shown at work: gate check's expect: refused
            if exc.status != REFUSED_STATUS or claim.get("expect") != "refused":
                raise
            print(refused_line(claim))
            print(f"     refused: {refusal_text(exc.detail)}")
            continue
        verdicts.append(verdict)
        ok = judged(verdict) == (claim.get("expect") or "pass") if check_expect else None
        print(line(verdict, ok))
        print(f"     {verdict['reason']}")
        for warning in verdict.get("warnings") or ():
            print(f"     warning: {warning}")
    return verdicts


def _serve(settings: Settings, port: int) -> None:
    """``gate serve`` on the demo's database until Ctrl-C (loopback: open mode)."""
    import uvicorn

    from ..api.app import create_app
    from ..server import listening_socket, prepare_database, socket_url

    try:
        sock = listening_socket("127.0.0.1", port)
    except OSError as exc:
        print(
            f"gate demo: port {port} is busy ({exc.strerror or exc}); serving on a free port "
            "instead",
            flush=True,
        )
        sock = listening_socket("127.0.0.1", 0)
    database = prepare_database(settings, migrate=True)
    url = socket_url(sock)
    print(f"gate demo: dashboard at {url}/ (serving until Ctrl-C)", flush=True)
    # the line `gate serve` prints, for whoever waits on it
    print(f"gate: listening on {url}", file=sys.stderr, flush=True)
    config = uvicorn.Config(
        create_app(settings.model_copy(update={"bind_host": "127.0.0.1"}), database),
        host="127.0.0.1",
        port=sock.getsockname()[1],
        log_level="warning",
    )
    try:
        uvicorn.Server(config).run(sockets=[sock])
    except KeyboardInterrupt:
        pass  # uvicorn shut down gracefully, then re-raised the Ctrl-C: the way to stop
    finally:
        sock.close()
        database.dispose()
    print("gate demo: stopped", flush=True)


def run_demo(
    data: str | None = None,
    claims_file: Path = CLAIMS_FILE,
    *,
    serve: bool = False,
    port: int = 8000,
) -> int:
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
            print(f"gate demo: dashboard at {server.url}/ while the demo runs", flush=True)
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
        print(f"gate demo: {summary} in {time.monotonic() - started:.0f} s", flush=True)
        if serve:
            _serve(settings, port)
        else:
            print("gate demo: the service stops now; `gate demo --serve` keeps the dashboard open")
    return 0


def demo(args: argparse.Namespace) -> int:
    claims = Path(args.claims) if args.claims else CLAIMS_FILE
    return run_demo(data=args.data, claims_file=claims, serve=args.serve, port=args.port)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("demo", help="the main job on the embedded default (SQLite, local)")
    p.add_argument("--data", default=None, help="a folder of committed result CSVs")
    p.add_argument(
        "--claims",
        default=None,
        metavar="FILE",
        help="a claim file (default: the paper's claims, shipped with the package)",
    )
    p.add_argument(
        "--serve",
        action="store_true",
        help="then keep the service and its dashboard running until Ctrl-C",
    )
    p.add_argument(
        "--port",
        type=int,
        default=8000,
        help="the port of --serve (default 8000; a free one when it is busy; 0 picks one)",
    )
    p.set_defaults(handler=demo)
