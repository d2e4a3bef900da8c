"""Time to evaluate a claim of each kind on 812 units through the HTTP API.

    python benchmarks/claims_api.py [--n-boot 10000]
    python benchmarks/claims_api.py --paper data/ [--workers 2] [--verdicts FILE]

Starts the service (the product's ``BackgroundServer``, a real uvicorn server in a
thread) on a fresh SQLite file, runs the synthetic producer's
``planted`` plan (812 source x target pairs of 29 bodies, the diversity grids and
the same-body seeds), starts the evaluation workers and waits for them, then posts one
claim of each kind and prints the wall time of each POST /claims (registration +
evaluation + storage), beside the time of the same evaluation called in-process (so the
HTTP and storage overhead is visible).

``--paper DATA`` instead posts the paper's claims (``paper.yaml``) on the committed
results, each run in a fresh interpreter: one at a time and ``--workers`` at a time with
the workers starting on the first claim (cold), and ``--workers`` at a time with them
started while the data load (warm), with the CPU seconds of the workers and of the
server. ``--verdicts FILE`` writes the cold concurrent run's answers, to compare versions.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx

from gate_service.api.evaluating import settings_pool
from gate_service.claims import ClaimData, RawRow, evaluate_claim, needs_rows
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.server import BackgroundServer
from gate_service.settings import Settings
from gate_service.verdicts.service import CLAIM
from producers.client import GateClient
from producers.runner import run_producer
from producers.synthetic import DIVERSITY, DIVERSITY_UNCONTROLLED, PAIRWISE, SAMEBODY
from schemas import ExperimentSpec, UnitTable

# One claim of each kind on the synthetic producer's experiments.
CLAIMS: dict[str, dict[str, Any]] = {
    "beats_baseline": {
        "name": "distance-beats-target-prior", "kind": "beats_baseline", "experiment": PAIRWISE,
        "outcome": "transfer_gain", "predictor": {"covariate": "distance", "sign": -1},
        "baselines": ["target_prior", "scratch_only", "class_bit"], "metric": "spearman",
        "bootstrap": {"scheme": "shared", "keys": ["source", "target"]}, "n_boot": 1000,
    },
    "association": {
        "name": "pairwise-law-distance", "kind": "association", "experiment": PAIRWISE,
        "outcome": "transfer_gain", "x": {"covariate": "distance"}, "metric": "spearman",
        # source and target are both synthetic bodies: the units imply the shared
        # (dyadic) scheme, and a weaker one is refused without a scheme_exception
        "direction": "negative", "bootstrap": {"scheme": "shared", "keys": ["source", "target"]},
        "n_boot": 1000,
    },
    "contrast": {
        "name": "diversity-helps-at-fixed-budget", "kind": "contrast", "experiment": DIVERSITY,
        "outcome": "success_fewshot", "factor": "k", "levels": [6, 1], "paired_by": ["heldout"],
        "direction": "greater", "volume_control": {"budget": "total_episodes"}, "n_boot": 1000,
    },
    "contrast_measures": {
        "name": "same-body-beats-cross-body", "kind": "contrast", "experiment": SAMEBODY,
        "measures": ["gain_same", "gain_cross"], "direction": "greater", "n_boot": 1000,
    },
    "flatness": {
        "name": "diversity-scaling-law", "kind": "flatness", "experiment": DIVERSITY_UNCONTROLLED,
        "outcome": "success_fewshot", "x": "k", "curve_by": "heldout", "n_boot": 1000,
    },
    "overdispersion": {
        "name": "sources-differ-beyond-noise", "kind": "overdispersion", "experiment": PAIRWISE,
        "outcome": "success_transfer", "group_by": "target",
    },
    "variance_components": {
        "name": "transfer-gain-variance", "kind": "variance_components", "experiment": PAIRWISE,
        "outcome": "transfer_gain", "factors": ["target", "source"],
    },
}


def in_process(url: str, claim: dict[str, object]) -> float:
    spec = CLAIM.validate_python(claim)
    experiment = ExperimentSpec.model_validate(httpx.get(f"{url}/experiments/{spec.experiment}").json()["spec"])
    table = UnitTable.model_validate(httpx.get(f"{url}/experiments/{spec.experiment}/units").json())
    rows = None
    if needs_rows(spec, experiment):
        got = httpx.get(f"{url}/experiments/{spec.experiment}/results", params={"limit": 10000}).json()
        rows = tuple(RawRow(r["unit"], r["replicate"], r["measures"], r["covariates"]) for r in got["rows"])
    bodies = {b["name"]: b["attributes"] for b in httpx.get(f"{url}/entities/synthetic_body").json()}
    data = ClaimData(experiment, table, rows, {"synthetic_body": bodies})
    started = time.perf_counter()
    evaluate_claim(spec, data)
    return time.perf_counter() - started


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of process `pid` so far (Linux /proc; 0 elsewhere)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _descendants(root: int) -> set[int]:
    """The live processes below `root` (Linux /proc): the evaluation workers and the fork
    server they are forked from (its imports are the workers' start)."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                parents[int(entry.name)] = int(
                    (entry / "stat").read_text().rsplit(")", 1)[1].split()[1]
                )
            except (OSError, ValueError):
                continue
    found: set[int] = set()
    frontier = {root}
    while frontier:
        frontier = {pid for pid, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


#: What differs between two evaluations of the same spec on the same data by design.
_NOT_COMPARED = ("evaluated_at",)


def paper_claims(
    data: Path, workers: int, *, prestart: bool = False, verdicts_out: Path | None = None
) -> dict[str, float]:
    """Seconds to post the paper's claims on ``data`` (a fresh service and a fresh
    evaluation pool, in this process), ``workers`` at a time, how many answered, and the
    CPU seconds the evaluation workers (with the fork server they start from) and this
    process (the server's threads and the client) used meanwhile. Loading the data is
    not timed; the workers' start is, on the first claim, unless ``prestart`` starts them
    as the data load (`EvaluationPool.start`, as `gate demo` does) and waits for them
    before the clock starts. ``verdicts_out``: where to write the answers (the verdicts,
    less `_NOT_COMPARED`, and the refusals) as JSON, to compare two versions' bytes."""
    import json
    from concurrent.futures import ThreadPoolExecutor

    from gate_service.cli.check import load_claims
    from gate_service.cli.demo import CLAIMS_FILE, load_data
    from gate_service.verdicts.pool import pool_for

    claims = load_claims(CLAIMS_FILE)
    with tempfile.TemporaryDirectory() as tmp:
        url = f"sqlite:///{Path(tmp) / 'gate.db'}"
        database = Database(url)
        upgrade(database.engine)
        settings = Settings(database_url=url, claim_workers=max(1, workers))
        evaluation = pool_for(
            settings.claim_workers, settings.claim_queue, settings.claim_time_limit_s
        )
        if prestart:
            evaluation.start()
        with BackgroundServer(settings, database) as server:
            with GateClient(server.url, timeout=600) as client:
                load_data(client, data)
            if prestart:  # every worker ready before the clock starts
                evaluation.wait_started(600)
            me = os.getpid()
            before = {pid: _cpu_s(pid) for pid in _descendants(me)}
            own = time.process_time()
            started = time.perf_counter()
            with ThreadPoolExecutor(max_workers=workers) as pool:
                answers = list(
                    pool.map(
                        lambda c: httpx.post(f"{server.url}/claims", json=c, timeout=900),
                        claims,
                    )
                )
            elapsed = time.perf_counter() - started
            own = time.process_time() - own
            worker_cpu = sum(_cpu_s(pid) - before.get(pid, 0.0) for pid in _descendants(me))
        database.dispose()
        evaluation.close()
    if verdicts_out is not None:
        bodies = []
        for answer in answers:
            body = answer.json()
            if isinstance(body, dict):
                for field in _NOT_COMPARED:
                    body.pop(field, None)
            bodies.append({"status": answer.status_code, "body": body})
        verdicts_out.write_text(json.dumps(bodies, indent=1, sort_keys=True) + "\n")
    return {
        "seconds": elapsed,
        "answered": sum(a.status_code in (200, 422) for a in answers),
        "worker_cpu": worker_cpu,
        "own_cpu": own,
    }


def _fresh(data: Path, workers: int, variant: str, verdicts_out: Path | None) -> dict[str, float]:
    """`paper_claims` in a fresh interpreter: a cold start is a cold start (no fork
    server, no imports, no caches left by the run before), on the same code as this one."""
    import json
    import subprocess
    import sys

    import gate_service

    env = dict(os.environ)
    root = str(Path(gate_service.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    command = [sys.executable, __file__, "--paper", str(data), "--workers", str(workers),
               "--variant", variant]
    if verdicts_out is not None:
        command += ["--verdicts", str(verdicts_out)]
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    result: dict[str, float] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-boot", type=int, default=10_000)
    parser.add_argument(
        "--paper",
        metavar="DATA",
        default=None,
        help="instead: the paper's claims on DATA (e.g. data/), one at a time vs --workers at once",
    )
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--verdicts",
        metavar="FILE",
        default=None,
        help="with --paper: write the cold concurrent run's answers (verdicts less "
        "evaluated_at) as JSON, to compare the bytes of two versions",
    )
    parser.add_argument("--variant", choices=("cold", "warm"), default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.paper is not None and args.variant is not None:  # one run, in a fresh process
        import contextlib
        import json

        with contextlib.redirect_stdout(open(os.devnull, "w")):  # noqa: SIM115 - the import lines
            result = paper_claims(
                Path(args.paper),
                args.workers,
                prestart=args.variant == "warm",
                verdicts_out=Path(args.verdicts) if args.verdicts else None,
            )
        print(json.dumps(result))
        return
    if args.paper is not None:
        data = Path(args.paper)
        print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
        out = Path(args.verdicts) if args.verdicts else None
        runs = [
            ("one at a time, workers start on the first claim", 1, "cold", None),
            (f"{args.workers} at a time, workers start on the first claim (cold)",
             args.workers, "cold", out),
            (f"{args.workers} at a time, workers started as the data loaded (warm, as gate "
             "demo does)", args.workers, "warm", None),
        ]
        seconds = []
        for label, workers, variant, verdicts in runs:
            got = _fresh(data, workers, variant, verdicts)
            seconds.append(got["seconds"])
            print(f"paper claims, {label}: {got['seconds']:.1f} s ({got['answered']:.0f} "
                  f"answered; CPU: workers and their fork server {got['worker_cpu']:.1f} s, "
                  f"server and client {got['own_cpu']:.1f} s)", flush=True)
        one, cold, warm = seconds
        print(f"speed-up against one at a time: {one / cold:.2f}x cold, {one / warm:.2f}x "
              "warm; goal: all of them under 10 s, cold")
        print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
        return
    with tempfile.TemporaryDirectory() as tmp:
        url = f"sqlite:///{Path(tmp) / 'gate.db'}"
        database = Database(url)
        upgrade(database.engine)
        settings = Settings(database_url=url)
        with BackgroundServer(settings, database) as server:
            with GateClient(server.url) as client:
                summary = run_producer("synthetic", "planted", client, workers=2, progress=False)
            print(summary.line())
            # the evaluation workers' start is --paper's cold figure, not a claim's time here
            settings_pool(settings).wait_started(600)
            print(f"{'claim kind':<22} {'units':>6} {'verdict':<13} {'POST /claims':>12} {'in-process':>11}")
            for kind, claim in sorted(CLAIMS.items()):
                body = {**claim, "name": f"bench-{claim['name']}"}
                if "n_boot" in body:
                    body["n_boot"] = args.n_boot
                started = time.perf_counter()
                answer = httpx.post(f"{server.url}/claims", json=body, timeout=600)
                elapsed = time.perf_counter() - started
                if answer.is_error:
                    print(answer.text)
                answer.raise_for_status()
                verdict = answer.json()
                local = in_process(server.url, body)
                print(f"{kind:<22} {verdict['n_units']:>6} {verdict['verdict']:<13} "
                      f"{elapsed:>10.2f} s {local:>9.2f} s")
        database.dispose()


if __name__ == "__main__":
    main()
