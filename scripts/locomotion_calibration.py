"""Scratch-only calibration of the locomotion task's hardness (docs/tasks.md, issue 22).

Runs the from-scratch behaviour-cloning arm (``policies.transfer.scratch_success``, the
same architecture, demonstrations and evaluation as every experiment) on the
locomotion task with the task constants given on the command line, and prints one JSON
line per (body, n_adapt, seed) and a summary. No transfer arm runs here: the hardness
is set on scratch alone, before any transfer run (paper §4.6's rule); the pattern is
``scripts/arm_calibration.py``'s.

    python scripts/locomotion_calibration.py --tolerance 0.4 --demo-noise 0.0 \\
        --bodies all --n-adapt 30 --seeds 0

``--expert-csv PATH`` runs the expert instead (``n_eval`` episodes per body and seed,
the task's ``run_expert_episodes``) and writes one row per (body, seed) to PATH, the
columns of ``embodiment.locomotion_expert`` plus the task version and wall seconds.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import time
from pathlib import Path

import numpy as np


def main() -> None:
    from producers.embodiment.tasks.locomotion import task as loco

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    for f in dataclasses.fields(loco.LocomotionConfig):
        parser.add_argument(f"--{f.name.replace('_', '-')}", type=type(f.default), default=None)
    parser.add_argument("--bodies", default="all", help='"all" or comma-separated quadrupeds')
    parser.add_argument("--n-adapt", type=int, nargs="+", default=[30])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--demo-noise", type=float, default=None)
    parser.add_argument("--n-eval", type=int, default=50)
    parser.add_argument(
        "--gait-stop",
        type=float,
        nargs=2,
        default=None,
        metavar=("STOP", "BAND"),
        help="override every body's gait stop and stop_band (m): the expert's own stopping "
        "tolerance, tried with the success radius",
    )
    parser.add_argument("--expert-csv", type=Path, default=None, help="run the expert instead")
    args = parser.parse_args()
    overrides = {
        f.name: getattr(args, f.name)
        for f in dataclasses.fields(loco.LocomotionConfig)
        if getattr(args, f.name) is not None
    }
    loco.DEFAULT_CONFIG = dataclasses.replace(loco.LocomotionConfig(), **overrides)
    if args.demo_noise is not None:  # the task's own DART noise (tasks.family), before use
        loco.DEMO_NOISE = args.demo_noise

    from producers.embodiment.policies import transfer
    from producers.embodiment.tasks.locomotion import expert

    stop = {}
    if args.gait_stop is not None:
        stop = {"stop": args.gait_stop[0], "stop_band": args.gait_stop[1]}
        cached = expert.gait_of

        def gait_of(robot: str) -> expert.GaitParams:
            return dataclasses.replace(cached(robot), **stop)

        expert.gait_of = gait_of  # type: ignore[assignment]

    bodies = loco.QUADRUPEDS if args.bodies == "all" else tuple(args.bodies.split(","))
    noise = {"demo_noise": loco.DEMO_NOISE}
    config = dataclasses.asdict(loco.DEFAULT_CONFIG)
    head = {"version": loco.TASK_VERSION, "config": config, **noise, **stop}
    print(json.dumps(head), flush=True)
    if args.expert_csv is not None:
        expert_table(bodies, args.seeds, args.n_eval, args.expert_csv)
        return
    summary: dict[str, list[float]] = {}
    for n_adapt in args.n_adapt:
        budget = transfer.Budget.from_dict({"n_adapt": n_adapt, "n_eval": args.n_eval})
        for body in bodies:
            for seed in args.seeds:
                t = time.perf_counter()
                success = transfer.scratch_success(body, seed, budget, None, "locomotion")
                summary.setdefault(f"{body}@{n_adapt}", []).append(success)
                line = {"body": body, "n_adapt": n_adapt, "seed": seed, "scratch": success}
                print(json.dumps({**line, "s": round(time.perf_counter() - t, 1)}), flush=True)
    means = {k: round(float(np.mean(v)), 3) for k, v in summary.items()}
    print(json.dumps({"mean_scratch": means}), flush=True)


def expert_table(bodies: tuple[str, ...], seeds: list[int], n: int, path: Path) -> None:
    """The expert's success per body and seed, printed and written to ``path``."""
    from producers.embodiment.sim.robots import get_robot
    from producers.embodiment.tasks.locomotion import episodes
    from producers.embodiment.tasks.locomotion import task as loco

    rows = []
    for body in bodies:
        for seed in seeds:
            s = episodes.run_expert_episodes(body, n, seed)
            row = {
                "robot": body,
                "seed": seed,
                "success": s.success_rate,
                "n_eval": s.n_episodes,
                "fell": s.fall_rate,
                "mean_final_distance": s.mean_final_distance,
                "success_radius": s.tolerance,
                "robot_class": get_robot(body).robot_class,
                "task_version": loco.TASK_VERSION,
                "wall_s": round(s.wall_time, 1),
            }
            print(json.dumps(row), flush=True)
            rows.append(row)
    with path.open("w", newline="") as out:
        writer = csv.DictWriter(out, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


if __name__ == "__main__":
    main()
