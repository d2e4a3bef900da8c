"""What the embodiment producer calls for locomotion: expert runs, demonstrations, evaluations.

The same functions and signatures as ``tasks.reach.episodes``, so the policy code
switches between tasks by module. Plain numpy results, no I/O; every function is
deterministic given ``seed`` (targets from ``numpy.random.default_rng(seed)``; the
expert has no randomness). The MuJoCo backend is the default; ``backend="mjx"`` runs
the same episodes under MJX.

``python -m producers.embodiment.tasks.locomotion.episodes --expert [--episodes 50]
[--seed 0]`` prints the expert's success per body (docs/locomotion.md).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from producers.embodiment.sim.episodes import (
    BACKENDS,
    Backend,
    Demonstrations,
    EpisodeStats,
    check_request,
    demonstrations_of,
    run_controller,
    summarise,
)
from producers.embodiment.sim.robots import get_robot
from producers.embodiment.sim.rollout import Array, ObservationPolicy, Rollout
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
    "Backend",
    "Demonstrations",
    "EpisodeStats",
    "demonstrations",
    "evaluate_policy",
    "evaluation_goals",
    "run_controller",
    "run_expert_episodes",
]


def _check(robot: str, n: int, seed: int, backend: str) -> None:
    if get_robot(robot).name not in QUADRUPEDS:
        raise ValueError(f"robot: {robot!r} is not one of the locomotion bodies {QUADRUPEDS}")
    check_request(n, seed, backend)


def evaluation_goals(
    robot: str, n: int, seed: int, *, config: LocomotionConfig | None = None
) -> np.ndarray:
    """``(n, 3)`` targets for ``seed``: the same for every policy evaluated on ``robot``."""
    return sample_goals(make_task(robot, config), np.random.default_rng(seed), n)


def _stats(task: LocomotionTask, rollout: Rollout, backend: Backend, wall: float) -> EpisodeStats:
    return summarise(task.robot.name, task, rollout, backend, wall, task.config.success_radius)


def run_expert_episodes(
    robot_name: str,
    n_episodes: int,
    seed: int,
    *,
    backend: Backend = "mujoco",
    config: LocomotionConfig | None = None,
    expert_config: GaitParams | None = None,
) -> EpisodeStats:
    """The expert on ``n_episodes`` targets drawn with ``seed``."""
    _check(robot_name, n_episodes, seed, backend)
    start = time.perf_counter()
    task = make_task(robot_name, config)
    goals = sample_goals(task, np.random.default_rng(seed), n_episodes)
    rollout = run_controller(task, goals, plan(task, goals, expert_config), backend)
    return _stats(task, rollout, backend, time.perf_counter() - start)


def demonstrations(
    robot_name: str,
    n: int,
    seed: int,
    *,
    backend: Backend = "mujoco",
    config: LocomotionConfig | None = None,
    expert_config: GaitParams | None = None,
) -> Demonstrations:
    """``n`` expert episodes (observation, action) on targets drawn with ``seed``."""
    _check(robot_name, n, seed, backend)
    task = make_task(robot_name, config)
    goals = sample_goals(task, np.random.default_rng(seed), n)
    rollout = run_controller(task, goals, plan(task, goals, expert_config), backend)
    return demonstrations_of(task.robot.name, rollout)


def evaluate_policy(
    robot_name: str,
    policy: Callable[[Array], Array],
    n_episodes: int,
    seed: int,
    *,
    backend: Backend = "mujoco",
    config: LocomotionConfig | None = None,
) -> EpisodeStats:
    """A policy ``(B, obs_dim) -> (B, nu)`` on ``evaluation_goals(robot_name, n_episodes, seed)``.

    The whole batch is passed at once; under MJX ``policy`` must be traceable.
    """
    _check(robot_name, n_episodes, seed, backend)
    start = time.perf_counter()
    task = make_task(robot_name, config)
    goals = evaluation_goals(robot_name, n_episodes, seed, config=config)
    rollout = run_controller(task, goals, ObservationPolicy(policy), backend)
    return _stats(task, rollout, backend, time.perf_counter() - start)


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
