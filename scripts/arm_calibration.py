"""Scratch-only calibration of the arm task's hardness (docs/tasks.md, issue 22).

Runs the from-scratch behaviour-cloning arm (``policies.transfer.scratch_success``, the
same architecture, demonstrations and evaluation as every experiment) on the arm task
with the task constants given on the command line, and prints one JSON line per
(body, n_adapt, seed) and a summary. No transfer arm runs here: the hardness is set on
scratch alone, before any transfer run (paper §4.6's rule).

    python scripts/arm_calibration.py --tolerance 0.05 --horizon 40 \\
        --bodies all --n-adapt 30 --seeds 0
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import numpy as np


def main() -> None:
    from producers.embodiment.tasks.arm import task as arm

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    for f in dataclasses.fields(arm.ArmConfig):
        parser.add_argument(f"--{f.name.replace('_', '-')}", type=type(f.default), default=None)
    parser.add_argument("--bodies", default="all", help='"all" or comma-separated arms')
    parser.add_argument("--n-adapt", type=int, nargs="+", default=[30])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--demo-noise", type=float, default=None)
    parser.add_argument("--n-eval", type=int, default=50)
    args = parser.parse_args()
    overrides = {
        f.name: getattr(args, f.name)
        for f in dataclasses.fields(arm.ArmConfig)
        if getattr(args, f.name) is not None
    }
    arm.DEFAULT_CONFIG = dataclasses.replace(arm.ArmConfig(), **overrides)

    from producers.embodiment.policies import transfer

    bodies = arm.ARMS if args.bodies == "all" else tuple(args.bodies.split(","))
    noise = {} if args.demo_noise is None else {"demo_noise": args.demo_noise}
    print(json.dumps({"config": dataclasses.asdict(arm.DEFAULT_CONFIG), **noise}), flush=True)
    summary: dict[str, list[float]] = {}
    for n_adapt in args.n_adapt:
        budget = transfer.Budget.from_dict({"n_adapt": n_adapt, "n_eval": args.n_eval, **noise})
        for body in bodies:
            for seed in args.seeds:
                t = time.perf_counter()
                success = transfer.scratch_success(body, seed, budget, None, "arm")
                summary.setdefault(f"{body}@{n_adapt}", []).append(success)
                line = {"body": body, "n_adapt": n_adapt, "seed": seed, "scratch": success}
                print(json.dumps({**line, "s": round(time.perf_counter() - t, 1)}), flush=True)
    means = {k: round(float(np.mean(v)), 3) for k, v in summary.items()}
    print(json.dumps({"mean_scratch": means}), flush=True)


if __name__ == "__main__":
    main()
