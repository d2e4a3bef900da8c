"""Scratch-only calibration of a task's hardness (docs/tasks.md, issue 22).

Runs the from-scratch behaviour-cloning arm (``policies.transfer.scratch_success``, the
same architecture, demonstrations and evaluation as every experiment) on the task of
``--family`` (``arm``, ``locomotion`` or ``humanoid``) with the task constants given on
the command line, and prints a JSON line of the task's version and config, one JSON
line per (body, n_adapt, seed) and a summary. No transfer arm runs here: the hardness
is set on scratch alone, before any transfer run (paper §4.6's rule).

    python scripts/calibrate.py --family arm --tolerance 0.05 --horizon 40 \\
        --bodies all --n-adapt 30 --seeds 0
    python scripts/calibrate.py --family locomotion --tolerance 0.4 --demo-noise 0.0 \\
        --bodies all --n-adapt 30 --seeds 0
    python scripts/calibrate.py --family locomotion --task-frame 14 --encoder-width 64 \\
        --bodies all --n-adapt 5 --seeds 100 101 102 103 104 105

Every field of the family's task config is a flag (``--family F --help`` lists them);
the run replaces the task's ``DEFAULT_CONFIG`` with it before any task is built.
``--demo-noise`` is the DART noise of the demonstrations: the task's own
``DEMO_NOISE`` where the task has one (locomotion: ``tasks.family`` uses it in place of
the budget's), else the budget's ``demo_noise``.

Locomotion only: ``--gait-stop STOP BAND`` overrides every body's gait stop and
stop_band, and ``--expert-csv PATH`` runs the expert instead (``n_eval`` episodes per
body and seed, the task's ``run_expert_episodes``) and writes one row per (body, seed)
to PATH, the columns of ``embodiment.locomotion_expert`` plus the task version and wall
seconds.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import importlib
import json
import time
from pathlib import Path
from types import ModuleType

import numpy as np

#: family -> (its task module's tuple of bodies, what ``--bodies`` lists)
BODIES = {
    "arm": ("ARMS", "arms"),
    "locomotion": ("QUADRUPEDS", "quadrupeds"),
    "humanoid": ("HUMANOIDS", "humanoids"),
}


def _task(family: str) -> ModuleType:
    return importlib.import_module(f"producers.embodiment.tasks.{family}.task")


def _parser(family: str | None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--family", choices=list(BODIES), required=True)
    if family is not None:
        for f in dataclasses.fields(type(_task(family).DEFAULT_CONFIG)):
            parser.add_argument(f"--{f.name.replace('_', '-')}", type=type(f.default), default=None)
    what = BODIES[family][1] if family is not None else "bodies of the family"
    parser.add_argument("--bodies", default="all", help=f'"all" or comma-separated {what}')
    parser.add_argument("--n-adapt", type=int, nargs="+", default=[30])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--demo-noise", type=float, default=None)
    parser.add_argument("--n-eval", type=int, default=50)
    parser.add_argument(
        "--interface",
        type=int,
        default=0,
        help="the policy's body/core interface width (the budget's; 0: the task's own)",
    )
    parser.add_argument(
        "--task-frame",
        type=int,
        default=0,
        help="the last W observation columns as the trunk's task frame (the budget's "
        "task_frame; 0: the task's own)",
    )
    parser.add_argument(
        "--encoder-width",
        type=int,
        default=0,
        help="the encoder's code width (the budget's encoder_width; 0: the interface's)",
    )
    if family == "locomotion":
        parser.add_argument(
            "--gait-stop",
            type=float,
            nargs=2,
            default=None,
            metavar=("STOP", "BAND"),
            help="override every body's gait stop and stop_band (m): the expert's own "
            "stopping tolerance, tried with the success radius",
        )
        parser.add_argument("--expert-csv", type=Path, default=None, help="run the expert instead")
    return parser


def main(argv: list[str] | None = None) -> None:
    first = argparse.ArgumentParser(add_help=False)
    first.add_argument("--family", choices=list(BODIES), default=None)
    family = first.parse_known_args(argv)[0].family
    args = _parser(family).parse_args(argv)
    task = _task(family)
    config_type = type(task.DEFAULT_CONFIG)
    overrides = {
        f.name: getattr(args, f.name)
        for f in dataclasses.fields(config_type)
        if getattr(args, f.name) is not None
    }
    task.DEFAULT_CONFIG = dataclasses.replace(config_type(), **overrides)
    own_noise = hasattr(task, "DEMO_NOISE")  # the task's own DART noise (tasks.family)
    if own_noise and args.demo_noise is not None:  # set before the family is built
        task.DEMO_NOISE = args.demo_noise

    from producers.embodiment.policies import transfer

    stop = _gait_stop(args.gait_stop) if family == "locomotion" else {}
    bodies = (
        getattr(task, BODIES[family][0]) if args.bodies == "all" else tuple(args.bodies.split(","))
    )
    budget_noise = {} if own_noise or args.demo_noise is None else {"demo_noise": args.demo_noise}
    noise = {"demo_noise": task.DEMO_NOISE} if own_noise else budget_noise
    config = dataclasses.asdict(task.DEFAULT_CONFIG)
    head = {"version": task.TASK_VERSION, "config": config, **noise, **stop}
    policy = {
        "interface": args.interface,
        "task_frame": args.task_frame,
        "encoder_width": args.encoder_width,
    }
    print(json.dumps({**head, **policy}), flush=True)
    if getattr(args, "expert_csv", None) is not None:
        expert_table(bodies, args.seeds, args.n_eval, args.expert_csv)
        return
    summary: dict[str, list[float]] = {}
    for n_adapt in args.n_adapt:
        budget = transfer.Budget.from_dict(
            {"n_adapt": n_adapt, "n_eval": args.n_eval, **policy, **budget_noise}
        )
        for body in bodies:
            for seed in args.seeds:
                t = time.perf_counter()
                success = transfer.scratch_success(body, seed, budget, None, family)
                summary.setdefault(f"{body}@{n_adapt}", []).append(success)
                line = {"body": body, "n_adapt": n_adapt, "seed": seed, "scratch": success}
                print(json.dumps({**line, "s": round(time.perf_counter() - t, 1)}), flush=True)
    means = {k: round(float(np.mean(v)), 3) for k, v in summary.items()}
    print(json.dumps({"mean_scratch": means}), flush=True)


def _gait_stop(gait_stop: list[float] | None) -> dict[str, float]:
    """Every locomotion body's gait with ``stop, stop_band = gait_stop``; ``{}`` if None."""
    if gait_stop is None:
        return {}
    from producers.embodiment.tasks.locomotion import expert

    stop = {"stop": gait_stop[0], "stop_band": gait_stop[1]}
    cached = expert.gait_of

    def gait_of(robot: str) -> expert.GaitParams:
        return dataclasses.replace(cached(robot), **stop)

    expert.gait_of = gait_of  # type: ignore[assignment]
    return stop


def expert_table(bodies: tuple[str, ...], seeds: list[int], n: int, path: Path) -> None:
    """The locomotion expert's success per body and seed, printed and written to ``path``."""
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
