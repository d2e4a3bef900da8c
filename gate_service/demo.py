"""``gate demo``: the main job on the embedded default.

For now it starts the service on a temporary SQLite file, registers an example
experiment, posts one batch over real HTTP, and prints the collapsed unit table.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from producers.client import GateClient
from schemas import ExperimentSpec, ProducerInfo, ResultRow

from .settings import Settings

EXAMPLE = ExperimentSpec.model_validate(
    {
        "name": "demo.pairwise.v1",
        "description": "example: transfer over ordered pairs of four bodies, three seeds",
        "unit_keys": ["source", "target"],
        "replicate_key": "seed",
        "measures": {
            "success_transfer": {"type": "proportion", "trials": "n_eval"},
            "success_scratch": {"type": "proportion", "trials": "n_eval"},
            "transfer_gain": {"type": "real"},
            "n_eval": {"type": "count"},
        },
        "covariates": {"distance": "real", "class_match": "bool"},
        "entities": {"source": "morphology", "target": "morphology"},
    }
)
BODIES = {"panda": "arm", "ur5e": "arm", "go2": "quadruped", "g1": "humanoid"}


def example_rows(seed: int = 0, n_eval: int = 50) -> list[ResultRow]:
    """Binomial successes for every ordered pair and three seeds (no planted effect)."""
    rng = np.random.default_rng(seed)
    producer = ProducerInfo(name="demo", version="0.1.0", run_id=f"demo-{seed}")
    scratch = {body: rng.uniform(0.1, 0.7) for body in BODIES}
    rows = []
    for source in BODIES:
        for target in BODIES:
            if source == target:
                continue
            distance = float(np.round(rng.uniform(0.5, 3.0), 3))
            for replicate in range(3):
                s_scratch = int(rng.binomial(n_eval, scratch[target])) / n_eval
                s_transfer = int(rng.binomial(n_eval, scratch[target])) / n_eval
                rows.append(
                    ResultRow(
                        unit={"source": source, "target": target},
                        replicate=replicate,
                        measures={
                            "success_transfer": s_transfer,
                            "success_scratch": s_scratch,
                            "transfer_gain": s_transfer - s_scratch,
                            "n_eval": n_eval,
                        },
                        covariates={
                            "distance": distance,
                            "class_match": BODIES[source] == BODIES[target],
                        },
                        producer=producer,
                    )
                )
    return rows


def _print_units(table: dict[str, object]) -> None:
    units = table["units"]
    assert isinstance(units, list)
    print(
        f"{table['experiment']}: {table['n_units']} independent units from {table['n_rows']} rows"
    )
    print(f"{'source':<8} {'target':<8} {'reps':>4} {'transfer':>9} {'scratch':>8} {'gain':>7}")
    for unit in units:
        m = unit["measures"]
        print(
            f"{unit['unit']['source']:<8} {unit['unit']['target']:<8} {unit['n_replicates']:>4} "
            f"{m['success_transfer']:>9.3f} {m['success_scratch']:>8.3f} {m['transfer_gain']:>+7.3f}"
        )


def run_demo(data: str | None = None) -> int:
    from .server import BackgroundServer, prepare_database

    if data is not None:
        from .cli import CliError

        raise CliError("--data is not supported yet: the committed full results come later")
    with tempfile.TemporaryDirectory(prefix="gate-demo-") as tmp:
        settings = Settings(database_url=f"sqlite:///{Path(tmp) / 'gate.db'}")
        database = prepare_database(settings, migrate=True)
        with BackgroundServer(settings, database) as server, GateClient(server.url) as client:
            print(f"gate demo: service on {server.url} (SQLite file {tmp}/gate.db)")
            client.register_experiment(EXAMPLE)
            rows = example_rows()
            answer = client.post_results(EXAMPLE.name, rows)
            print(
                f"posted {len(rows)} rows: {answer.inserted} inserted, {answer.duplicates} duplicates"
            )
            _print_units(client.units(EXAMPLE.name))
        database.dispose()
    return 0
