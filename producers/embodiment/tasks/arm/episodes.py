"""The arm task's episode functions: expert runs, demonstrations, evaluations (the
reach task's, on ``arm.task``). Deterministic given ``seed``; MuJoCo C by default,
``backend="mjx"`` runs the same episodes under MJX."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from producers.embodiment.sim.episodes import (
    Backend,
    Demonstrations,
    EpisodeStats,
    check_request,
    demonstrations_of,
    run_controller,
    summarise,
)
from producers.embodiment.sim.rollout import Array, ObservationPolicy
from producers.embodiment.tasks.arm.expert import ExpertConfig, plan
from producers.embodiment.tasks.arm.task import ArmConfig, make_task
from producers.embodiment.tasks.reach.task import sample_goals


def evaluation_goals(
    robot: str, n: int, seed: int, *, config: ArmConfig | None = None
) -> np.ndarray:
    """``(n, 3)`` goals for ``seed``: the same for every policy evaluated on ``robot``."""
    return sample_goals(make_task(robot, config), np.random.default_rng(seed), n)


def run_expert_episodes(
    robot_name: str,
    n_episodes: int,
    seed: int,
    *,
    backend: Backend = "mujoco",
    config: ArmConfig | None = None,
    expert_config: ExpertConfig | None = None,
) -> EpisodeStats:
    """The expert on ``n_episodes`` goals drawn with ``seed``."""
    check_request(n_episodes, seed, backend)
    start = time.perf_counter()
    task = make_task(robot_name, config)
    goals = evaluation_goals(robot_name, n_episodes, seed, config=config)
    rollout = run_controller(task, goals, plan(task, goals, expert_config), backend)
    wall = time.perf_counter() - start
    return summarise(task.robot.name, task, rollout, backend, wall, task.tolerance_m)


def demonstrations(
    robot_name: str, n: int, seed: int, *, backend: Backend = "mujoco"
) -> Demonstrations:
    """``n`` clean expert episodes (observation, action) on goals drawn with ``seed``."""
    check_request(n, seed, backend)
    task = make_task(robot_name)
    goals = evaluation_goals(robot_name, n, seed)
    rollout = run_controller(task, goals, plan(task, goals), backend)
    return demonstrations_of(task.robot.name, rollout)


def evaluate_policy(
    robot_name: str,
    policy: Callable[[Array], Array],
    n_episodes: int,
    seed: int,
    *,
    backend: Backend = "mujoco",
) -> EpisodeStats:
    """A policy ``(B, obs_dim) -> (B, nu)`` on ``evaluation_goals(robot_name, n, seed)``."""
    check_request(n_episodes, seed, backend)
    start = time.perf_counter()
    task = make_task(robot_name)
    goals = evaluation_goals(robot_name, n_episodes, seed)
    rollout = run_controller(task, goals, ObservationPolicy(policy), backend)
    wall = time.perf_counter() - start
    return summarise(task.robot.name, task, rollout, backend, wall, task.tolerance_m)
