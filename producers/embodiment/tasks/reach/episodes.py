"""What the embodiment producer calls: expert runs, demonstrations, evaluations.

Plain numpy results, no I/O. Every function is deterministic given ``seed``:
goals come from ``numpy.random.default_rng(seed)`` and the expert's IK
restarts from ``ExpertConfig.seed``. The MuJoCo backend is the default; pass
``backend="mjx"`` to run the same episodes under MJX (JAX must be installed).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from producers.embodiment.sim import backend_mujoco
from producers.embodiment.sim.robots import get_robot
from producers.embodiment.sim.rollout import Array, Controller, ObservationPolicy, Rollout
from producers.embodiment.tasks.reach.expert import ExpertConfig, plan
from producers.embodiment.tasks.reach.task import ReachConfig, ReachTask, make_task, sample_goals

Backend = Literal["mujoco", "mjx"]
BACKENDS: tuple[Backend, ...] = ("mujoco", "mjx")


@dataclass(frozen=True)
class EpisodeStats:
    """Summary of ``n_episodes`` episodes of one body."""

    robot: str
    backend: Backend
    n_episodes: int
    success_rate: float
    mean_final_distance: float  # metres
    tolerance: float  # success radius, metres
    env_steps: int  # control steps simulated, n_episodes * horizon
    physics_steps: int  # env_steps * n_substeps
    wall_time: float  # seconds, including MJX compilation on a first call


@dataclass(frozen=True)
class Demonstrations:
    """Expert trajectories: ``n`` episodes of ``T`` control steps."""

    robot: str
    observations: np.ndarray  # (n, T, obs_dim)
    actions: np.ndarray  # (n, T, nu), normalised to [-1, 1]
    goals: np.ndarray  # (n, 3)
    success: np.ndarray  # (n,) bool
    final_distance: np.ndarray  # (n,) metres


def _check(robot: str, n: int, seed: int, backend: str) -> None:
    get_robot(robot)
    if n < 1:
        raise ValueError(f"n_episodes: must be at least 1, got {n}")
    if not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed: must be a non-negative integer, got {seed!r}")
    if backend not in BACKENDS:
        raise ValueError(f"backend: must be one of {BACKENDS}, got {backend!r}")


@functools.lru_cache(maxsize=8)
def _mjx_runner(task: ReachTask):  # -> backend_mjx.MjxRunner; cached to reuse compilations
    from producers.embodiment.sim.backend_mjx import MjxRunner

    return MjxRunner(task)


def run_controller(
    task: ReachTask, goals: np.ndarray, controller: Controller, backend: Backend = "mujoco"
) -> Rollout:
    """One batch of episodes on the chosen backend."""
    if backend == "mjx":
        return _mjx_runner(task).run(goals, controller)
    return backend_mujoco.run(task, goals, controller)


def evaluation_goals(
    robot: str, n: int, seed: int, *, config: ReachConfig | None = None
) -> np.ndarray:
    """``(n, 3)`` goals for ``seed``: the same for every policy evaluated on ``robot``."""
    return sample_goals(make_task(robot, config), np.random.default_rng(seed), n)


def _stats(task: ReachTask, rollout: Rollout, backend: Backend, wall: float) -> EpisodeStats:
    env_steps = rollout.n_episodes * rollout.horizon
    return EpisodeStats(
        robot=task.robot.name,
        backend=backend,
        n_episodes=rollout.n_episodes,
        success_rate=float(rollout.success.mean()),
        mean_final_distance=float(rollout.final_distance.mean()),
        tolerance=task.tolerance_m,
        env_steps=env_steps,
        physics_steps=env_steps * task.n_substeps,
        wall_time=wall,
    )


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
    return Demonstrations(
        robot=task.robot.name,
        observations=rollout.observations,
        actions=rollout.actions,
        goals=rollout.goals,
        success=rollout.success,
        final_distance=rollout.final_distance,
    )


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
