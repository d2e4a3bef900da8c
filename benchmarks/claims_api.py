"""Time to evaluate a claim of each kind on 812 units through the HTTP API.

    python benchmarks/claims_api.py [--n-boot 10000]

Starts ``gate serve`` on a fresh SQLite file, runs the synthetic producer's
``planted`` plan (812 source x target pairs of 29 bodies, the diversity grids and
the same-body seeds), then posts one claim of each kind and prints the wall time
of each POST /claims (registration + evaluation + storage), beside the time of the
same evaluation called in-process (so the HTTP and storage overhead is visible).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import httpx

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gate_service.claim_service import CLAIM  # noqa: E402
from gate_service.claims import ClaimData, RawRow, evaluate_claim, needs_rows  # noqa: E402
from gate_service.db.engine import Database  # noqa: E402
from gate_service.db.migrate import upgrade  # noqa: E402
from producers.client import GateClient  # noqa: E402
from producers.runner import run_producer  # noqa: E402
from schemas import ExperimentSpec, UnitTable  # noqa: E402
from tests.conftest import start_server  # noqa: E402
from tests.service.test_claims_api import CLAIMS  # noqa: E402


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-boot", type=int, default=10_000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        url = f"sqlite:///{Path(tmp) / 'gate.db'}"
        database = Database(url)
        upgrade(database.engine)
        database.dispose()
        server = start_server(url, Path(tmp) / "server.log")
        try:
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
        finally:
            server.stop()


if __name__ == "__main__":
    main()
