"""What the embodiment producer calls: expert runs, demonstrations, evaluations.

Plain numpy results, no I/O. Every function is deterministic given ``seed``:
goals come from ``numpy.random.default_rng(seed)`` and the expert's IK
restarts from ``ExpertConfig.seed``. The MuJoCo backend is the default; pass
``backend="mjx"`` to run the same episodes under MJX (JAX must be installed).
"""

from __future__ import annotations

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
from producers.embodiment.tasks.reach.expert import ExpertConfig, plan
from producers.embodiment.tasks.reach.task import ReachConfig, ReachTask, make_task, sample_goals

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
    get_robot(robot)
    check_request(n, seed, backend)


def evaluation_goals(
    robot: str, n: int, seed: int, *, config: ReachConfig | None = None
) -> np.ndarray:
    """``(n, 3)`` goals for ``seed``: the same for every policy evaluated on ``robot``."""
    return sample_goals(make_task(robot, config), np.random.default_rng(seed), n)


def _stats(task: ReachTask, rollout: Rollout, backend: Backend, wall: float) -> EpisodeStats:
    return summarise(task.robot.name, task, rollout, backend, wall, task.tolerance_m)


def run_expert_episodes(
    robot_name: str,
    n_episodes: int,
    seed: int,
    *,
    backend: Backend = "mujoco",
    config: ReachConfig | None = None,
    expert_config: ExpertConfig | None = None,
) -> EpisodeStats:
    """The expert on ``n_episodes`` goals drawn with ``seed``."""
    _check(robot_name, n_episodes, seed, backend)
    start = time.perf_counter()
    task = make_task(robot_name, config)
    goals = sample_goals(task, np.random.default_rng(seed), n_episodes)
    rollout = run_controller(
        task, goals, plan(task, goals, expert_config or ExpertConfig()), backend
    )
    return _stats(task, rollout, backend, time.perf_counter() - start)


def demonstrations(
    robot_name: str,
    n: int,
    seed: int,
    *,
    backend: Backend = "mujoco",
    config: ReachConfig | None = None,
    expert_config: ExpertConfig | None = None,
) -> Demonstrations:
    """``n`` expert episodes (observation, action) on goals drawn with ``seed``."""
    _check(robot_name, n, seed, backend)
    task = make_task(robot_name, config)
    goals = sample_goals(task, np.random.default_rng(seed), n)
    rollout = run_controller(
        task, goals, plan(task, goals, expert_config or ExpertConfig()), backend
    )
    return demonstrations_of(task.robot.name, rollout)


def evaluate_policy(
    robot_name: str,
    policy: Callable[[Array], Array],
    n_episodes: int,
    seed: int,
    *,
    backend: Backend = "mujoco",
    config: ReachConfig | None = None,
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
