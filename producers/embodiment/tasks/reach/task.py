"""The reach task: one definition for all 29 bodies and both backends.

An episode starts at the home pose with zero velocity and a goal for the
designated end effector. Every ``1 / control_hz`` seconds the policy sees an
observation and sends an action; the physics runs ``n_substeps`` steps of the
task model's timestep in between (the body's own, split where its stiffest
servo needs it; see ``task_model``). After ``horizon`` control steps the episode
succeeds if the effector is within ``tolerance * reach`` of the goal, where
``reach`` is the stretched length of the effector's chain at home.

Goals come from the body's own reachable workspace: the chain's actuated
joints are drawn uniformly within ``goal_spread`` of their range around home
(coupled joints follow their joint equalities), and the goal is the effector
position that forward kinematics gives; goals closer than
``min_goal_distance`` tolerances to the home effector are redrawn.

Observation, per body (``n`` joints, all normalised so bodies compare):
``[(q - mid) / half_range, qdot * control_dt / half_range,
R_base^T (goal - effector) / reach, R_base^T (effector - base) / reach]``,
``2 n + 6`` numbers. Action: one number in ``[-1, 1]`` per actuator, a joint
position target over the joint's range (a raw ctrl over ``ctrlrange`` for
tendon actuators such as grippers).

The array functions take ``xp`` (``numpy`` or ``jax.numpy``) so the MuJoCo
and MJX backends run the very same arithmetic.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from producers.embodiment.sim.robots import Robot, get_robot
from producers.embodiment.sim.rollout import Array, TaskBase, control_substeps
from producers.embodiment.sim.task_model import (
    TaskModel,
    build_task_model,
    chain_configurations,
    effector_positions,
)

#: The version of the task's definition, recorded in every experiment's protocol: bump it
#: whenever a change here (goals, horizon, tolerance, observation) changes the rows, so
#: that rows of the old and the new task never mix in one experiment.
TASK_VERSION = "reach.v1"


@dataclass(frozen=True)
class ReachConfig:
    """Task constants shared by every body."""

    control_hz: float = 20.0
    horizon: int = 40  # control steps per episode (2 s at 20 Hz)
    tolerance: float = 0.05  # success radius, as a fraction of the chain's reach
    goal_spread: float = 1.0  # fraction of each joint range (around home) goals come from
    min_goal_distance: float = 2.0  # goals nearer than this many tolerances are redrawn

    def __post_init__(self) -> None:
        if not self.control_hz > 0:
            raise ValueError(f"control_hz: must be positive, got {self.control_hz}")
        if self.horizon < 1:
            raise ValueError(f"horizon: must be at least 1, got {self.horizon}")
        if not self.tolerance > 0:
            raise ValueError(f"tolerance: must be positive, got {self.tolerance}")
        if not 0 < self.goal_spread <= 1:
            raise ValueError(f"goal_spread: must be in (0, 1], got {self.goal_spread}")
        if self.min_goal_distance < 0:
            raise ValueError(
                f"min_goal_distance: must be non-negative, got {self.min_goal_distance}"
            )


@dataclass(frozen=True, eq=False)
class ReachTask(TaskBase[TaskModel, ReachConfig]):
    """One body's reach task: the welded model plus the task constants."""

    @property
    def obs_dim(self) -> int:
        return 2 * self.body.n + 6

    @property
    def tolerance_m(self) -> float:
        return self.config.tolerance * self.body.reach

    @property
    def home_ctrl(self) -> np.ndarray:
        return action_to_ctrl(self, self.body.home_action[None], np)[0]

    def observation(
        self, qpos: Array, qvel: Array, effector: Array, goal: Array, t: Any, xp: ModuleType
    ) -> Array:
        return observe(self, qpos, qvel, effector, goal, xp)  # a reach has no clock

    # The rest of the backends' side of the task (``sim.rollout.Task``).
    def action_to_ctrl(self, action: Array, xp: ModuleType = np) -> Array:
        return action_to_ctrl(self, action, xp)

    def fallen(self, qpos: Array, xp: ModuleType = np) -> Array:
        return xp.zeros(qpos.shape[:-1], dtype=bool)  # a welded base never falls

    def is_success(self, final_distance: Array, fell: Array) -> Array:
        return is_success(self, final_distance)


@functools.cache
def _make_task(name: str, config: ReachConfig) -> ReachTask:
    body = build_task_model(name)
    n_substeps = control_substeps(name, config.control_hz, body.model)
    return ReachTask(body, config, n_substeps)


def make_task(robot: Robot | str, config: ReachConfig | None = None) -> ReachTask:
    """The reach task of ``robot``, built once per process and config."""
    return _make_task(get_robot(robot).name, config or ReachConfig())


def observe(
    task: ReachTask, qpos: Array, qvel: Array, effector: Array, goal: Array, xp: ModuleType = np
) -> Array:
    """Observations ``(B, 2n + 6)`` from ``qpos, qvel (B, n)``, ``effector, goal (B, 3)``."""
    b = task.body
    mid = 0.5 * (b.joint_high + b.joint_low)
    half = 0.5 * (b.joint_high - b.joint_low)
    rot, scale = b.base_rot, 1.0 / b.reach
    return xp.concatenate(
        [
            (qpos - mid) / half,
            qvel * (task.control_dt / half),
            ((goal - effector) @ rot) * scale,
            ((effector - b.base_pos) @ rot) * scale,
        ],
        axis=-1,
    )


def action_to_ctrl(task: ReachTask, action: Array, xp: ModuleType = np) -> Array:
    """MuJoCo ``ctrl (B, nu)`` for normalised actions ``(B, nu)``, clipped to [-1, 1]."""
    b = task.body
    unit = 0.5 * (xp.clip(action, -1.0, 1.0) + 1.0)
    return (b.target_low + unit * (b.target_high - b.target_low)) * b.ctrl_scale


def target_to_action(task: ReachTask, target: Array, xp: ModuleType = np) -> Array:
    """Inverse of ``action_to_ctrl`` before scaling: targets ``(B, nu)`` to actions."""
    b = task.body
    return xp.clip(2.0 * (target - b.target_low) / (b.target_high - b.target_low) - 1.0, -1.0, 1.0)


def is_success(task: ReachTask, final_distance: Array) -> Array:
    """Whether each final distance ``(B,)`` is within the task tolerance."""
    return final_distance <= task.tolerance_m


def home_effector(task: ReachTask) -> np.ndarray:
    """Effector position ``(3,)`` at the home pose."""
    return effector_positions(task.body, task.body.home_qpos[None])[0]


def sample_goals(task: ReachTask, rng: np.random.Generator, n: int) -> np.ndarray:
    """``(n, 3)`` goals from the body's reachable workspace (see module docstring)."""
    if n < 0:
        raise ValueError(f"n: must be non-negative, got {n}")
    start = home_effector(task)
    floor = task.config.min_goal_distance * task.tolerance_m
    goals = np.empty((0, 3))
    for _ in range(100):
        if len(goals) >= n:
            break
        qpos = chain_configurations(
            task.body, rng, 2 * (n - len(goals)) + 1, task.config.goal_spread
        )
        candidates = effector_positions(task.body, qpos)
        far = np.linalg.norm(candidates - start, axis=1) >= floor
        goals = np.concatenate([goals, candidates[far]])
    if len(goals) < n:
        raise RuntimeError(
            f"{task.robot.name}: could not draw {n} goals beyond {floor:.3f} m of home"
        )
    return goals[:n]
