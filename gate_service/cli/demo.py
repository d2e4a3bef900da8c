"""``gate demo``: the main job on the embedded default (SQLite, local executor).

Starts the service on a temporary SQLite file and, over the real HTTP API, loads the
committed full results (``--data DIR``, by default ``./data`` of a checkout) with a
short live synthetic production beside them, or, with ``--smoke`` (or where no data
are found, as from a wheel), runs the embodiment producer's ``smoke`` plan (real MuJoCo
simulation, behaviour cloning, transfer); then posts the paper's claims
(``claims/paper.yaml`` beside this module, shipped in the wheel; ``--claims FILE`` for
others) as many at a time as the service evaluates, and prints the verdicts in the
file's order, a summary and the dashboard's URL. With ``--serve`` the service then keeps running on the same SQLite
file, on ``--port`` (8000; an ephemeral port when that is busy), until Ctrl-C.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from producers.client import GateClient, ServiceRefused
from schemas import Entity

from ..settings import Settings
from .check import (
    REFUSED_STATUS,
    claim_timeout,
    judged,
    line,
    load_claims,
    post_claim,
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


def _post(client: GateClient, claim: dict[str, Any]) -> dict[str, Any] | str:
    """The claim's verdict, or the service's reason for refusing it as the file expected.
    Waited for as gate check waits (the server's limit; never posted twice)."""
    wait_s = claim_timeout(client.health(), None)
    try:
        verdict: dict[str, Any] = post_claim(client, claim, wait_s, wait_s)
    except ServiceRefused as exc:  # a guard shown at work: gate check's expect: refused
        if exc.status != REFUSED_STATUS or claim.get("expect") != "refused":
            raise
        return refusal_text(exc.detail)
    return verdict


def _claims(
    client: GateClient, claims: list[dict[str, Any]], *, check_expect: bool, workers: int
) -> list[dict[str, Any]]:
    """Post every claim, ``workers`` at a time (the service's evaluation pool runs them
    side by side), then print them in the file's order: one line each, then its reason."""
    done = 0
    answers: list[dict[str, Any] | str] = [""] * len(claims)
    # a positive control is answered before the claims that name it (their verdicts are
    # served with its verdict): the controls first, then everything else, side by side
    named = {
        r["control"] for c in claims for r in c.get("requires") or () if isinstance(r, dict)
    }
    waves = [
        [i for i, c in enumerate(claims) if c["name"] in named],
        [i for i, c in enumerate(claims) if c["name"] not in named],
    ]
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        for wave in waves:
            futures = {pool.submit(_post, client, claims[i]): i for i in wave}
            for future in as_completed(futures):
                answers[futures[future]] = future.result()
                done += 1
                if done % 5 == 0 or done == len(claims):
                    print(f"gate demo: {done} of {len(claims)} claims evaluated", flush=True)
    verdicts = []
    for claim, answer in zip(claims, answers, strict=True):
        if isinstance(answer, str):
            print(refused_line(claim))
            print(f"     refused: {answer}")
            continue
        verdicts.append(answer)
        ok = judged(answer) == (claim.get("expect") or "pass") if check_expect else None
        print(line(answer, ok))
        print(f"     {answer['reason']}")
        for warning in answer.get("warnings") or ():
            print(f"     warning: {warning}")
    return verdicts


#: The live production beside the committed data: the synthetic producer, small.
LIVE_PLAN = {"base": "smoke"}


def _live(url: str, out: list[str]) -> None:
    """A short synthetic production through the same service, so the pipeline is seen."""
    from producers.runner import run_producer

    with tempfile.TemporaryDirectory(prefix="gate-demo-plan-") as tmp:
        plan = Path(tmp) / "live.json"
        plan.write_text(json.dumps(LIVE_PLAN))
        with GateClient(url, timeout=600) as client:
            summary = run_producer("synthetic", str(plan), client, workers=0, progress=False)
    out.append(f"gate demo: live synthetic production: {summary.line()}")


def _summary(verdicts: list[dict[str, Any]], claims: list[dict[str, Any]], seconds: float) -> str:
    counts: dict[str, int] = {}
    for verdict in verdicts:
        counts[verdict["verdict"]] = counts.get(verdict["verdict"], 0) + 1
    words = ", ".join(f"{n} {word}" for word, n in sorted(counts.items()))
    refused = len(claims) - len(verdicts)
    return (
        f"gate demo: {len(claims)} claims in {seconds:.0f} s: {words}"
        + (f", {refused} refused as expected" if refused else "")
    )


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
    from ..server import BackgroundServer, prepare_database, start_evaluation_workers

    started = time.monotonic()
    claims = load_claims(claims_file)
    if data is None:
        # the smoke plan is far too small for 10,000-draw intervals to matter; keep it quick
        claims = [{**c, "n_boot": min(int(c.get("n_boot", 10_000)), 2_000)} for c in claims]
    with tempfile.TemporaryDirectory(prefix="gate-demo-") as tmp:
        settings = Settings(database_url=f"sqlite:///{Path(tmp) / 'gate.db'}")
        database = prepare_database(settings, migrate=True)
        # the evaluation workers import the evaluators (seconds of CPU each) while the
        # data load, not on the first claim's clock
        start_evaluation_workers(settings)
        # a claim can take longer than a read's default minute on a busy machine; a retried
        # POST of a claim still being evaluated would be refused as changed meanwhile
        client_timeout = 600.0
        with (
            BackgroundServer(settings, database) as server,
            GateClient(server.url, timeout=client_timeout) as client,
        ):
            print(f"gate demo: service on {server.url} (SQLite {tmp}/gate.db)")
            print(f"gate demo: dashboard at {server.url}/ while the demo runs", flush=True)
            live: list[str] = []
            if data is None:
                _produce(client)
                beside = None
            else:
                load_data(client, Path(data))
                beside = threading.Thread(target=_live, args=(server.url, live), daemon=True)
                beside.start()
            for experiment in EXPERIMENTS:
                try:
                    table = client.units(experiment)
                except ServiceRefused as exc:  # 404: an experiment the data do not hold
                    if exc.status != 404:
                        raise
                    continue
                print(f"{experiment}: {table['n_units']} units from {table['n_rows']} rows")
            print(f"claims from {claims_file}: verdict, estimate, CI, strongest baseline")
            # the expectations are those of the full data; the smoke plan only shows the path
            verdicts = _claims(
                client, claims, check_expect=data is not None, workers=settings.claim_workers
            )
            if beside is not None:
                beside.join(timeout=300)
                print(*live, sep="\n")
            print(_summary(verdicts, claims, time.monotonic() - started), flush=True)
            print(f"gate demo: dashboard at {server.url}/ (until the demo ends)", flush=True)
        database.dispose()
        if serve:
            _serve(settings, port)
        else:
            print("gate demo: the service stops now; `gate demo --serve` keeps the dashboard open")
    return 0


def committed_data(folder: Path | None = None) -> Path | None:
    """``data/`` of a checkout (the current folder's), when it holds the committed results."""
    folder = folder if folder is not None else Path.cwd() / "data"
    needed = (folder / "entities.morphology.json", folder / "embodiment.pairwise.v1.csv")
    return folder if all(path.is_file() for path in needed) else None


def demo(args: argparse.Namespace) -> int:
    claims = Path(args.claims) if args.claims else CLAIMS_FILE
    data = args.data
    if data is None and not args.smoke:
        found = committed_data()
        if found is not None:
            print(f"gate demo: the committed results in {found} (--smoke simulates instead)")
            data = str(found)
    return run_demo(data=data, claims_file=claims, serve=args.serve, port=args.port)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("demo", help="the main job on the embedded default (SQLite, local)")
    p.add_argument(
        "--data",
        default=None,
        help="a folder of committed result CSVs (default: ./data when it holds them)",
    )
    p.add_argument(
        "--smoke",
        action="store_true",
        help="run the embodiment producer's smoke plan (MuJoCo) instead of loading data",
    )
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
