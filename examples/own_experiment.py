"""Your own experiment, end to end: register it, post rows from a DataFrame, ask a claim.

    gate serve --port 8000 &          # or any gate you can reach, with a token
    python examples/own_experiment.py --url http://127.0.0.1:8000

Twelve tasks, three seeds each, two policies' success rates: does the new policy beat
the old one, paired by task (the task is the independent unit, seeds are averaged)?
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

from gate_client import Gate

EXPERIMENT = {
    "name": "example.policies.v1",
    "description": "success of a new and an old policy on the same tasks",
    "unit_keys": ["task"],
    "replicate_key": "seed",
    "measures": {
        "success_new": {"type": "proportion"},
        "success_old": {"type": "proportion"},
    },
}

CLAIM = {
    "name": "example-new-beats-old",
    "kind": "contrast",
    "experiment": "example.policies.v1",
    "hypothesis": "the new policy succeeds more often than the old one on the same task",
    "measures": ["success_new", "success_old"],
    "direction": "greater",
}


def make_rows(seed: int = 0) -> pd.DataFrame:
    """Your results, one line per (task, seed): here simulated, with a real +0.1 effect."""
    rng = np.random.default_rng(seed)
    tasks = [f"task{i:02d}" for i in range(12)]
    difficulty = rng.uniform(0.2, 0.7, size=len(tasks))
    lines = []
    for task, base in zip(tasks, difficulty, strict=True):
        for s in range(3):
            old = float(np.clip(base + rng.normal(0, 0.05), 0, 1))
            new = float(np.clip(base + 0.1 + rng.normal(0, 0.05), 0, 1))
            lines.append({"task": task, "seed": s, "success_new": new, "success_old": old})
    return pd.DataFrame(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", default="http://127.0.0.1:8000")
    parser.add_argument("--token", default=None)
    args = parser.parse_args()

    with Gate(args.url, args.token) as g:
        g.register(EXPERIMENT)
        print(g.post(make_rows()))
        verdict = g.claim(CLAIM)
        print(verdict.verdict, "-", verdict.reason)


if __name__ == "__main__":
    main()
