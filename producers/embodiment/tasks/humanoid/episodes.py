"""The humanoid task's episode functions: expert runs, demonstrations, evaluations.

The stand-and-reach task's `tasks.episodes.TaskEpisodes`. Deterministic given ``seed``;
MuJoCo C by default, ``backend="mjx"`` runs the same episodes under MJX.

``python -m producers.embodiment.tasks.humanoid.episodes --expert [--episodes 50]
[--seed 0] [--csv PATH] [bodies...]`` prints the expert's success per body, and with
``--csv`` writes the table (``data/embodiment.humanoid_expert.v1.csv``, docs/tasks.md).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json

from producers.embodiment.sim.episodes import Backend, Demonstrations, EpisodeStats
from producers.embodiment.sim.robots import get_robot
from producers.embodiment.tasks.episodes import TaskEpisodes
from producers.embodiment.tasks.humanoid import task as humanoid
from producers.embodiment.tasks.humanoid.expert import ExpertConfig, plan
from producers.embodiment.tasks.humanoid.task import (
    HUMANOIDS,
    HumanoidConfig,
    HumanoidTask,
    make_task,
    sample_goals,
)

__all__ = [
    "EPISODES",
    "Backend",
    "Demonstrations",
    "EpisodeStats",
    "demonstrations",
    "evaluate_policy",
    "evaluation_goals",
    "run_expert_episodes",
]


def _humanoid(robot: str) -> None:
    if get_robot(robot).name not in HUMANOIDS:
        raise ValueError(f"robot: {robot!r} is not one of the humanoid bodies {HUMANOIDS}")


EPISODES: TaskEpisodes[HumanoidTask, HumanoidConfig, ExpertConfig] = TaskEpisodes(
    make_task=make_task,
    sample_goals=sample_goals,
    plan=plan,
    success_radius=lambda task: task.tolerance_m,
    check_robot=_humanoid,
)
evaluation_goals = EPISODES.evaluation_goals
run_expert_episodes = EPISODES.run_expert_episodes
demonstrations = EPISODES.demonstrations
evaluate_policy = EPISODES.evaluate_policy


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="The humanoid expert's success per body.")
    parser.add_argument("--expert", action="store_true", help="run the expert (the only mode)")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--csv", default=None, help="also write the table to this CSV file")
    parser.add_argument("bodies", nargs="*", default=list(HUMANOIDS))
    args = parser.parse_args(argv)
    if not args.expert:
        parser.error("nothing to do: pass --expert")
    rows: list[dict[str, object]] = []
    print(
        "| body | episodes | seed | success | fell | mean final distance (m) | tolerance (m) | wall (s) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for robot in args.bodies:
        try:
            s = run_expert_episodes(robot, args.episodes, args.seed)
        except ValueError as error:
            parser.error(str(error))
        print(
            f"| {robot} | {s.n_episodes} | {args.seed} | {s.success_rate:.2f} | "
            f"{s.fall_rate:.2f} | {s.mean_final_distance:.3f} | {s.tolerance:.3f} | "
            f"{s.wall_time:.1f} |",
            flush=True,
        )
        rows.append(
            {
                "robot": s.robot,
                "seed": args.seed,
                "n_episodes": s.n_episodes,
                "success": s.success_rate,
                "fall_rate": s.fall_rate,
                "mean_final_distance": s.mean_final_distance,
                "tolerance": s.tolerance,
                "backend": s.backend,
                "robot_class": "humanoid",
                "task_version": humanoid.TASK_VERSION,
                "config": json.dumps(dataclasses.asdict(humanoid.DEFAULT_CONFIG)),
                "wall_s": round(s.wall_time, 2),
            }
        )
    if args.csv:
        with open(args.csv, "w", newline="") as out:
            writer = csv.DictWriter(out, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
