"""Time to evaluate a claim of each kind on 812 units through the HTTP API.

    python benchmarks/claims_api.py [--n-boot 10000]
    python benchmarks/claims_api.py --paper data/ [--workers 2]

Starts the service (the product's ``BackgroundServer``, a real uvicorn server in a
thread) on a fresh SQLite file, runs the synthetic producer's
``planted`` plan (812 source x target pairs of 29 bodies, the diversity grids and
the same-body seeds), then posts one claim of each kind and prints the wall time
of each POST /claims (registration + evaluation + storage), beside the time of the
same evaluation called in-process (so the HTTP and storage overhead is visible).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx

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
        "bootstrap": {"scheme": "cluster", "keys": ["target"]}, "n_boot": 1000,
    },
    "association": {
        "name": "pairwise-law-distance", "kind": "association", "experiment": PAIRWISE,
        "outcome": "transfer_gain", "x": {"covariate": "distance"}, "metric": "spearman",
        "direction": "negative", "bootstrap": {"scheme": "crossed", "keys": ["source", "target"]},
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


def paper_claims(
    data: Path, workers: int, *, prestart: bool = False
) -> tuple[float, int, float, float]:
    """Seconds to post the paper's claims on ``data`` (a fresh service and a fresh
    evaluation pool), ``workers`` at a time, how many answered, and the CPU seconds the
    evaluation workers and this process (the server's threads and the client) used
    meanwhile. Loading the data is not timed; the workers' start is, on the first claim,
    unless ``prestart`` starts them as the data load (`EvaluationPool.start`, as `gate
    demo` does)."""
    from concurrent.futures import ThreadPoolExecutor

    from gate_service.cli.check import load_claims
    from gate_service.cli.demo import CLAIMS_FILE, load_data
    from gate_service.verdicts import pool as pool_module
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
                ready = [evaluation._take() for _ in range(evaluation.workers)]
                for worker in ready:
                    evaluation._idle.put(worker)
            before = {w.process.pid: _cpu_s(w.process.pid) for w in evaluation._live}
            own = time.process_time()
            started = time.perf_counter()
            with ThreadPoolExecutor(max_workers=workers) as pool:
                codes = list(
                    pool.map(
                        lambda c: httpx.post(f"{server.url}/claims", json=c, timeout=900).status_code,
                        claims,
                    )
                )
            elapsed = time.perf_counter() - started
            own = time.process_time() - own
            worker_cpu = sum(
                _cpu_s(w.process.pid) - before.get(w.process.pid, 0.0) for w in evaluation._live
            )
        database.dispose()
        evaluation.close()  # the next run starts its own workers
        with pool_module._POOLS_LOCK:
            pool_module._POOLS.clear()
    return elapsed, sum(code in (200, 422) for code in codes), worker_cpu, own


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
    args = parser.parse_args()
    if args.paper is not None:
        print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
        one, n_one, cpu_one, own_one = paper_claims(Path(args.paper), 1)
        many, n_many, cpu_many, own_many = paper_claims(Path(args.paper), args.workers)
        print(f"paper claims, one at a time:        {one:7.1f} s ({n_one} answered; "
              f"CPU: workers {cpu_one:.1f} s, server and client {own_one:.1f} s)")
        print(f"paper claims, {args.workers} at a time (concurrent): {many:7.1f} s ({n_many} "
              f"answered; CPU: workers {cpu_many:.1f} s, server and client {own_many:.1f} s)")
        warm, n_warm, cpu_warm, own_warm = paper_claims(
            Path(args.paper), args.workers, prestart=True
        )
        print(f"paper claims, {args.workers} at a time, workers started as the data loaded "
              f"(as gate demo does): {warm:7.1f} s ({n_warm} answered; CPU: workers "
              f"{cpu_warm:.1f} s, server and client {own_warm:.1f} s)")
        print(f"speed-up {one / many:.2f}x concurrent, {one / warm:.2f}x concurrent with the "
              "workers started; goal: all of them under 10 s")
        print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
        return
    with tempfile.TemporaryDirectory() as tmp:
        url = f"sqlite:///{Path(tmp) / 'gate.db'}"
        database = Database(url)
        upgrade(database.engine)
        with BackgroundServer(Settings(database_url=url), database) as server:
            with GateClient(server.url) as client:
                summary = run_producer("synthetic", "planted", client, workers=2, progress=False)
            print(summary.line())
            print(f"{'claim kind':<22} {'units':>6} {'verdict':<13} {'POST /claims':>12} {'in-process':>11}")
            for kind, claim in sorted(CLAIMS.items()):
                body = {**claim, "name": f"bench-{claim['name']}"}
                if "n_boot" in body:
                    body["n_boot"] = args.n_boot
                started = time.perf_counter()
                answer = httpx.post(f"{server.url}/claims", json=body, timeout=600)
                elapsed = time.perf_counter() - started
                answer.raise_for_status()
                verdict = answer.json()
                local = in_process(server.url, body)
                print(f"{kind:<22} {verdict['n_units']:>6} {verdict['verdict']:<13} "
                      f"{elapsed:>10.2f} s {local:>9.2f} s")
        database.dispose()


if __name__ == "__main__":
    main()
