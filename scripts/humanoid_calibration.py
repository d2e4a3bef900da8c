"""Scratch-only calibration of the humanoid task's hardness (docs/tasks.md, issue 22).

Runs the from-scratch behaviour-cloning arm (``policies.transfer.scratch_success``, the
same architecture, demonstrations and evaluation as every experiment) on the humanoid
stand-and-reach task with the task constants given on the command line, and prints one JSON line per
(body, n_adapt, seed) and a summary. No transfer arm runs here: the hardness is set on
scratch alone, before any transfer run (paper §4.6's rule).

    python scripts/humanoid_calibration.py --tolerance 0.15 --horizon 60 \\
        --bodies all --n-adapt 30 --seeds 0
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import numpy as np


def main() -> None:
    from producers.embodiment.tasks.humanoid import task as humanoid

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    for f in dataclasses.fields(humanoid.HumanoidConfig):
        parser.add_argument(f"--{f.name.replace('_', '-')}", type=type(f.default), default=None)
    parser.add_argument("--bodies", default="all", help='"all" or comma-separated humanoids')
    parser.add_argument("--n-adapt", type=int, nargs="+", default=[30])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--demo-noise", type=float, default=None)
    parser.add_argument("--n-eval", type=int, default=50)
    args = parser.parse_args()
    overrides = {
        f.name: getattr(args, f.name)
        for f in dataclasses.fields(humanoid.HumanoidConfig)
        if getattr(args, f.name) is not None
    }
    humanoid.DEFAULT_CONFIG = dataclasses.replace(humanoid.HumanoidConfig(), **overrides)

    from producers.embodiment.policies import transfer

    bodies = humanoid.HUMANOIDS if args.bodies == "all" else tuple(args.bodies.split(","))
    noise = {} if args.demo_noise is None else {"demo_noise": args.demo_noise}
    print(json.dumps({"config": dataclasses.asdict(humanoid.DEFAULT_CONFIG), **noise}), flush=True)
    summary: dict[str, list[float]] = {}
    for n_adapt in args.n_adapt:
        budget = transfer.Budget.from_dict({"n_adapt": n_adapt, "n_eval": args.n_eval, **noise})
        for body in bodies:
            for seed in args.seeds:
                t = time.perf_counter()
                success = transfer.scratch_success(body, seed, budget, None, "humanoid")
                summary.setdefault(f"{body}@{n_adapt}", []).append(success)
                line = {"body": body, "n_adapt": n_adapt, "seed": seed, "scratch": success}
                print(json.dumps({**line, "s": round(time.perf_counter() - t, 1)}), flush=True)
    means = {k: round(float(np.mean(v)), 3) for k, v in summary.items()}
    print(json.dumps({"mean_scratch": means}), flush=True)


if __name__ == "__main__":
    main()
