"""Cost that depends on the claim, not on the store: the same calls on an empty and a full store.

    python benchmarks/store_scale.py [--experiments 1000] [--repeats 15]

Builds two SQLite stores in a temporary folder. Both hold the measured experiment
(40 units: ordered pairs of 7 bodies less two, entities with 13 features). The full
one also holds `--experiments` other experiments of the same shape, each with 33 more
entities of the same kind that no row names (about 40 entities per experiment, as in
the store of issue 10: 10,700 entities over 267 experiments) and one evaluated
claim with its verdict. Then, against two real ``gate serve`` processes (one per
store, each with its own evaluation pool), calls interleaved so that the machine's
load falls on both alike, it times

- ``GET /verdicts`` (the whole dashboard; goal < 200 ms at any store size),
- ``GET /verdicts?experiment=<measured>`` (one experiment's claims),
- ``POST /claims`` of a new beats_baseline claim on the measured experiment
  (registration, snapshot, evaluation in a worker, storage; goal < 0.5 s),

and prints the median of `--repeats` calls on each store beside their ratio
(goal <= 1.5x). The full dashboard necessarily grows with the claims it lists
(1,000 verdicts against 1); its goal is the absolute bound.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import httpx
import numpy as np

from gate_service.db import experiments, results
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.db.models import EntityRow
from gate_service.verdicts import service
from gate_service.verdicts.service import CLAIM
from schemas import ExperimentSpec, ResultBatch

BODIES = 7
UNITS = 40  # 7 x 6 ordered pairs = 42, less two
SPARE_ENTITIES = 33
FEATURES = 13
MEASURED = "scale.measured.v1"
KIND = "scale_body"


def experiment(name: str) -> ExperimentSpec:
    return ExperimentSpec.model_validate(
        {
            "name": name,
            "description": "store-scale benchmark",
            "unit_keys": ["source", "target"],
            "replicate_key": "seed",
            "measures": {"transfer_gain": {"type": "real"}, "success_scratch": {"type": "real"}},
            "covariates": {"distance": "real"},
            "entities": {"source": KIND, "target": KIND},
            "roles": {"target": "target", "source": "source", "scratch": "success_scratch",
                      "class": "class"},
        }
    )


def _entity_rows(prefix: str, count: int, rng: np.random.Generator) -> list[EntityRow]:
    now = datetime.now(UTC)
    return [
        EntityRow(
            kind=KIND,
            name=f"{prefix}.b{j}",
            attributes=json.dumps(
                {
                    "class": "arm" if j % 2 == 0 else "legged",
                    "features": {
                        f"f{k}": float(v) for k, v in enumerate(rng.normal(size=FEATURES))
                    },
                },
                sort_keys=True,
                separators=(",", ":"),
            ),
            version=1,
            updated_at=now,
        )
        for j in range(count)
    ]


def _rows(prefix: str, rng: np.random.Generator) -> dict[str, Any]:
    bodies = [f"{prefix}.b{j}" for j in range(BODIES)]
    pairs = [(s, t) for s in bodies for t in bodies if s != t][:UNITS]
    scratch = {t: float(rng.uniform()) for t in bodies}
    return {
        "rows": [
            {
                "unit": {"source": s, "target": t},
                "replicate": 0,
                "measures": {"transfer_gain": float(rng.normal()), "success_scratch": scratch[t]},
                "covariates": {"distance": float(rng.normal())},
                "producer": {"name": "store_scale", "version": "1", "run_id": "bench"},
            }
            for s, t in pairs
        ]
    }


def claim(name: str, experiment_name: str, n_boot: int = 1000) -> dict[str, Any]:
    return {
        "name": name,
        "kind": "beats_baseline",
        "experiment": experiment_name,
        "outcome": "transfer_gain",
        "predictor": {"covariate": "distance", "sign": -1},
        "baselines": ["target_prior", "scratch_only", "class_bit"],
        "metric": "spearman",
        "bootstrap": {"scheme": "iid"},
        # iid on pairs is weaker than the design's shared scheme (issue 25): stated, so the
        # figures stay comparable with the earlier runs of this benchmark
        "scheme_exception": "a store-scale benchmark: what it times is the store, not the scheme",
        "n_boot": n_boot,
        "seed": 0,
    }


def add_experiment(database: Database, prefix: str, rng: np.random.Generator) -> str:
    """One experiment of 40 units with its 7 bodies and 33 spare entities."""
    name = f"{prefix}.v1" if not prefix.endswith(".v1") else prefix
    with database.session() as session:
        experiments.register(session, experiment(name))
    with database.session() as session:
        session.add_all(_entity_rows(prefix, BODIES + SPARE_ENTITIES, rng))
        session.commit()
    with database.session() as session:
        # a parsed batch: the store's checked path, not the HTTP fast path being measured
        # elsewhere
        results.ingest(session, name, ResultBatch.model_validate(_rows(prefix, rng)))
    return name


def populate(database: Database, n_experiments: int, *, n_boot: int = 200, start: int = 0) -> None:
    """`n_experiments` more experiments (numbered from `start`), each with one evaluated
    claim (evaluated in-process)."""
    rng = np.random.default_rng(1 + start)
    for i in range(start, start + n_experiments):
        name = add_experiment(database, f"scale.other{i:04d}", rng)
        service.submit(database, CLAIM.validate_python(claim(f"other-{i:04d}", name, n_boot)))


@contextmanager
def serve(url: str, log: Path) -> Iterator[str]:
    """A real ``gate serve`` process on the store `url`; yields its base URL."""
    env = {**os.environ, "GATE_DATABASE_URL": url}
    command = [sys.executable, "-m", "gate_service.cli", "serve", "--port", "0"]
    with log.open("wb") as out:
        process = subprocess.Popen(
            [*command, "--log-level", "warning"], env=env, stdout=out, stderr=subprocess.PIPE
        )
    assert process.stderr is not None
    try:
        deadline = time.monotonic() + 120
        base = None
        while base is None and time.monotonic() < deadline:
            line = process.stderr.readline().decode(errors="replace").strip()
            if line.startswith("gate: listening on "):
                base = line.removeprefix("gate: listening on ")
            elif not line and process.poll() is not None:
                break
        if base is None:
            raise RuntimeError(f"gate serve did not start on {url}")
        yield base
    finally:
        process.terminate()
        process.wait(timeout=30)


def measure(urls: dict[str, str], repeats: int) -> dict[str, dict[str, float]]:
    """The median time (ms) of each call on each server, the servers' calls interleaved
    so that a change of the machine's load falls on both alike."""
    clients = {label: httpx.Client(base_url=url, timeout=600) for label, url in urls.items()}
    counter = iter(range(1_000_000))

    def post(client: httpx.Client) -> None:
        answer = client.post("/claims", json=claim(f"measured-{next(counter)}", MEASURED))
        assert answer.status_code == 200, answer.text

    def dashboard(client: httpx.Client) -> None:
        assert client.get("/verdicts").status_code == 200

    def one(client: httpx.Client) -> None:
        assert client.get("/verdicts", params={"experiment": MEASURED}).status_code == 200

    calls = {
        "GET /verdicts": dashboard,
        "GET /verdicts?experiment=": one,
        "POST /claims (40 units)": post,
    }
    times: dict[str, dict[str, list[float]]] = {
        label: {name: [] for name in calls} for label in urls
    }
    for client in clients.values():  # start each server's evaluation worker, warm caches
        post(client)
        dashboard(client)
    for _ in range(repeats):
        for name, call in calls.items():
            for label, client in clients.items():
                started = time.perf_counter()
                call(client)
                times[label][name].append(1000 * (time.perf_counter() - started))
    for client in clients.values():
        client.close()
    return {
        label: {name: statistics.median(values) for name, values in per.items()}
        for label, per in times.items()
    }


def run(folder: Path, n_experiments: int, repeats: int) -> None:
    urls = {}
    for label, others in (("empty", 0), ("full", n_experiments)):
        url = f"sqlite:///{folder / label}.db"
        database = Database(url)
        upgrade(database.engine)
        started = time.perf_counter()
        add_experiment(database, MEASURED, np.random.default_rng(0))
        populate(database, others)
        database.dispose()
        print(
            f"{label} store: {others} other experiments and claims, built in "
            f"{time.perf_counter() - started:.0f} s",
            flush=True,
        )
        urls[label] = url
    with (
        serve(urls["empty"], folder / "empty.log") as empty,
        serve(urls["full"], folder / "full.log") as full,
    ):
        figures = measure({"empty": empty, "full": full}, repeats)
    print(f"\n{'call':<28}{'empty (ms)':>12}{'full (ms)':>12}{'ratio':>8}   goal")
    goals = {
        "GET /verdicts": "< 200 ms",
        "GET /verdicts?experiment=": "<= 1.5x",
        "POST /claims (40 units)": "< 500 ms, <= 1.5x",
    }
    for call in figures["empty"]:
        empty_ms, full_ms = figures["empty"][call], figures["full"][call]
        print(
            f"{call:<28}{empty_ms:>12.1f}{full_ms:>12.1f}{full_ms / empty_ms:>7.2f}x   "
            f"{goals[call]}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiments", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        run(Path(folder), args.experiments, args.repeats)


if __name__ == "__main__":
    main()
