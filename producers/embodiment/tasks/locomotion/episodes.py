"""What the embodiment producer calls for locomotion: expert runs, demonstrations, evaluations.

The locomotion task's `tasks.episodes.TaskEpisodes`: the same functions and signatures
as ``tasks.reach.episodes``, so the policy code switches between tasks by module. Plain
numpy results, no I/O; every function is deterministic given ``seed`` (targets from
``numpy.random.default_rng(seed)``; the expert has no randomness). The MuJoCo backend
is the default; ``backend="mjx"`` runs the same episodes under MJX.

``python -m producers.embodiment.tasks.locomotion.episodes --expert [--episodes 50]
[--seed 0]`` prints the expert's success per body (docs/locomotion.md).
"""

from __future__ import annotations

import argparse

from producers.embodiment.sim.episodes import (
    BACKENDS,
    Backend,
    Demonstrations,
    EpisodeStats,
    run_controller,
)
from producers.embodiment.sim.robots import get_robot
from producers.embodiment.tasks.episodes import TaskEpisodes
from producers.embodiment.tasks.locomotion.expert import GaitParams, plan
from producers.embodiment.tasks.locomotion.task import (
    QUADRUPEDS,
    LocomotionConfig,
    LocomotionTask,
    make_task,
    sample_goals,
)

__all__ = [
    "BACKENDS",
    "EPISODES",
    "Backend",
    "Demonstrations",
    "EpisodeStats",
    "demonstrations",
    "evaluate_policy",
    "evaluation_goals",
    "run_controller",
    "run_expert_episodes",
]


def _quadruped(robot: str) -> None:
    if get_robot(robot).name not in QUADRUPEDS:
        raise ValueError(f"robot: {robot!r} is not one of the locomotion bodies {QUADRUPEDS}")


EPISODES: TaskEpisodes[LocomotionTask, LocomotionConfig, GaitParams] = TaskEpisodes(
    make_task=make_task,
    sample_goals=sample_goals,
    plan=plan,
    success_radius=lambda task: task.success_radius,
    check_robot=_quadruped,
)
evaluation_goals = EPISODES.evaluation_goals
run_expert_episodes = EPISODES.run_expert_episodes
demonstrations = EPISODES.demonstrations
evaluate_policy = EPISODES.evaluate_policy


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="The locomotion expert's success per body.")
    parser.add_argument("--expert", action="store_true", help="run the expert (the only mode)")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("bodies", nargs="*", default=list(QUADRUPEDS))
    args = parser.parse_args(argv)
    if not args.expert:
        parser.error("nothing to do: pass --expert")
    print("| body | episodes | seed | success | fell | mean final distance (m) | wall (s) |")
    print("|---|---|---|---|---|---|---|")
    for robot in args.bodies:
        try:
            s = run_expert_episodes(robot, args.episodes, args.seed)
        except ValueError as error:
            parser.error(str(error))
        print(
            f"| {robot} | {s.n_episodes} | {args.seed} | {s.success_rate:.2f} | "
            f"{s.fall_rate:.2f} | {s.mean_final_distance:.3f} | {s.wall_time:.1f} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
