"""What every task's episode functions share: the backend choice, the argument checks,
one batch on either backend, and the two summaries they return.

``tasks.reach.episodes`` and ``tasks.locomotion.episodes`` build their expert runs,
demonstrations and evaluations from these, so both tasks answer with the same
``EpisodeStats`` and ``Demonstrations`` (a task that cannot fall reports a fall rate of 0).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from producers.embodiment.sim import backend_mujoco
from producers.embodiment.sim.rollout import Controller, Rollout, Task

Backend = Literal["mujoco", "mjx"]
BACKENDS: tuple[Backend, ...] = ("mujoco", "mjx")


@dataclass(frozen=True)
class EpisodeStats:
    """Summary of ``n_episodes`` episodes of one body."""

    robot: str
    backend: Backend
    n_episodes: int
    success_rate: float
    mean_final_distance: float  # metres (locomotion: horizontal)
    tolerance: float  # success radius, metres
    env_steps: int  # control steps simulated, n_episodes * horizon
    physics_steps: int  # env_steps * n_substeps
    wall_time: float  # seconds, including MJX compilation on a first call
    fall_rate: float = 0.0  # fraction of episodes that fell (reach: never)


@dataclass(frozen=True)
class Demonstrations:
    """Expert trajectories: ``n`` episodes of ``T`` control steps."""

    robot: str
    observations: np.ndarray  # (n, T, obs_dim)
    actions: np.ndarray  # (n, T, nu), normalised to [-1, 1]
    goals: np.ndarray  # (n, 3)
    success: np.ndarray  # (n,) bool
    final_distance: np.ndarray  # (n,) metres


def check_request(n: int, seed: int, backend: str) -> None:
    """The episode count, seed and backend of a request (the body is the task's to check)."""
    if n < 1:
        raise ValueError(f"n_episodes: must be at least 1, got {n}")
    if not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed: must be a non-negative integer, got {seed!r}")
    if backend not in BACKENDS:
        raise ValueError(f"backend: must be one of {BACKENDS}, got {backend!r}")


@functools.lru_cache(maxsize=8)
def _mjx_runner(task: Any) -> Any:  # backend_mjx.MjxRunner; cached to reuse compilations
    from producers.embodiment.sim.backend_mjx import MjxRunner

    return MjxRunner(task)


def run_controller(
    task: Task, goals: np.ndarray, controller: Controller, backend: Backend = "mujoco"
) -> Rollout:
    """One batch of episodes on the chosen backend."""
    if backend == "mjx":
        runner = _mjx_runner(task)  # type: ignore[arg-type]  # tasks are frozen, hashable
        rollout: Rollout = runner.run(goals, controller)
        return rollout
    return backend_mujoco.run(task, goals, controller)


def summarise(
    robot: str, task: Task, rollout: Rollout, backend: Backend, wall: float, tolerance: float
) -> EpisodeStats:
    """``EpisodeStats`` of one batch; ``tolerance`` is the task's success radius."""
    env_steps = rollout.n_episodes * rollout.horizon
    return EpisodeStats(
        robot=robot,
        backend=backend,
        n_episodes=rollout.n_episodes,
        success_rate=float(rollout.success.mean()),
        mean_final_distance=float(rollout.final_distance.mean()),
        tolerance=tolerance,
        env_steps=env_steps,
        physics_steps=env_steps * task.n_substeps,
        wall_time=wall,
        fall_rate=float(rollout.fell.mean()),
    )


def demonstrations_of(robot: str, rollout: Rollout) -> Demonstrations:
    """The observation-action pairs of an expert's batch."""
    return Demonstrations(
        robot=robot,
        observations=rollout.observations,
        actions=rollout.actions,
        goals=rollout.goals,
        success=rollout.success,
        final_distance=rollout.final_distance,
    )
