"""Cost that depends on the claim, not on the store: the same calls on an empty and a full store.

    python benchmarks/store_scale.py [--experiments 1000] [--repeats 7]

Builds two SQLite stores in a temporary folder. Both hold the measured experiment
(40 units: ordered pairs of 7 bodies less two, entities with 13 features). The full
one also holds `--experiments` other experiments of the same shape, each with 33 more
entities of the same kind that no row names (about 40 entities per experiment, as in
the store of issue 10: 10,700 entities over 267 experiments) and one evaluated
claim with its verdict. Then, against a real server (`BackgroundServer`, the
service's own evaluation pool), it times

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
import statistics
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import httpx
import numpy as np

from gate_service import claim_service
from gate_service.claim_service import CLAIM
from gate_service.db import experiments, results
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.db.models import EntityRow
from gate_service.server import BackgroundServer
from gate_service.settings import Settings
from schemas import ExperimentSpec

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
        results.ingest(session, name, json.dumps(_rows(prefix, rng)))
    return name


def populate(database: Database, n_experiments: int, *, n_boot: int = 200, start: int = 0) -> None:
    """`n_experiments` more experiments (numbered from `start`), each with one evaluated
    claim (evaluated in-process)."""
    rng = np.random.default_rng(1 + start)
    for i in range(start, start + n_experiments):
        name = add_experiment(database, f"scale.other{i:04d}", rng)
        claim_service.submit(database, CLAIM.validate_python(claim(f"other-{i:04d}", name, n_boot)))


def _median_ms(call: Any, repeats: int) -> float:
    times = []
    for i in range(repeats):
        started = time.perf_counter()
        call(i)
        times.append(1000 * (time.perf_counter() - started))
    return statistics.median(times)


def measure(url: str, repeats: int, tag: str) -> dict[str, float]:
    with httpx.Client(base_url=url, timeout=600) as client:

        def post(i: int) -> None:
            answer = client.post("/claims", json=claim(f"measured-{tag}-{i}", MEASURED))
            assert answer.status_code == 200, answer.text

        def dashboard(_: int) -> None:
            assert client.get("/verdicts").status_code == 200

        def one(_: int) -> None:
            assert client.get("/verdicts", params={"experiment": MEASURED}).status_code == 200

        post(-1)  # starts the evaluation workers
        return {
            "GET /verdicts": _median_ms(dashboard, repeats),
            "GET /verdicts?experiment=": _median_ms(one, repeats),
            "POST /claims (40 units)": _median_ms(post, repeats),
        }


def run(folder: Path, n_experiments: int, repeats: int) -> None:
    figures: dict[str, dict[str, float]] = {}
    for label, others in (("empty", 0), ("full", n_experiments)):
        url = f"sqlite:///{folder / label}.db"
        database = Database(url)
        upgrade(database.engine)
        started = time.perf_counter()
        add_experiment(database, MEASURED, np.random.default_rng(0))
        populate(database, others)
        print(
            f"{label} store: {others} other experiments and claims, built in "
            f"{time.perf_counter() - started:.0f} s",
            flush=True,
        )
        with BackgroundServer(Settings(database_url=url), database) as server:
            figures[label] = measure(server.url, repeats, label)
        database.dispose()
    print(f"\n{'call':<28}{'empty (ms)':>12}{'full (ms)':>12}{'ratio':>8}   goal")
    goals = {
        "GET /verdicts": "< 200 ms",
        "GET /verdicts?experiment=": "<= 1.5x",
        "POST /claims (40 units)": "< 500 ms, <= 1.5x",
    }
    for call in figures["empty"]:
        empty, full = figures["empty"][call], figures["full"][call]
        print(f"{call:<28}{empty:>12.1f}{full:>12.1f}{full / empty:>7.2f}x   {goals[call]}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiments", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        run(Path(folder), args.experiments, args.repeats)


if __name__ == "__main__":
    main()
