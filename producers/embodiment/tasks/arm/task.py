"""The arm task: reach to a goal with gravity on, for the 14 fixed-base arms.

One definition for both backends. The model is the reach task's welded body
(``sim.task_model``: base fixed, keyframes dropped, torque motors as PD servos, the
``implicitfast`` integrator) with **gravity on** and every body's ``gravcomp`` cleared,
so the arm's own position servos hold it up (it sags unless the command leads the
joint by the gravity load over the servo stiffness). Contacts stay off: a reach in
free space touches nothing, and the Menagerie arms exclude their own adjacent links.

An episode starts at the home pose with zero velocity and the home command, and a goal
for the designated end effector drawn from the reachable workspace as in ``reach``
(``goal_spread`` of each chain joint's range around home, goals nearer than
``min_goal_distance`` tolerances to the home effector redrawn). Every
``1 / control_hz`` seconds the policy sees an observation and sends an action.

**Success rule.** After ``horizon`` control steps the episode succeeds iff the
effector is within ``tolerance * reach`` of the goal (``reach``: the stretched length
of the effector chain at home). The arm cannot fall.

**Observation** (``2 n + 9`` numbers): the body's own state, then a body-independent
task frame (``TASK_FRAME`` = 9 numbers, the last columns)::

    [(q - mid) / half, qdot * control_dt / half,                       body state (2 n)
     R^T (goal - effector) / reach, R^T (effector - base) / reach,
     R^T (goal - base) / reach]                                       task frame (9)

``R`` is the base's world rotation. The task frame names the goal and the hand in the
same units on every arm, so a policy core that reads it directly (``policies``, the
``task_frame`` of a layout) can carry a task solution across bodies. **Action**: one
number in ``[-1, 1]`` per actuator, a joint position target over the joint's range, as
in ``reach``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from producers.embodiment.sim.robots import ROBOTS, get_robot
from producers.embodiment.sim.rollout import Array, control_substeps
from producers.embodiment.sim.task_model import build_task_model
from producers.embodiment.tasks.reach.task import ReachConfig, ReachTask
from producers.embodiment.tasks.reach.task import observe as reach_observe

#: Recorded in every experiment's protocol; bump it whenever a change here changes rows.
TASK_VERSION = "arm.v1"
TASK_FRAME = 9  # the task frame's width: the last columns of the observation
ARMS: tuple[str, ...] = tuple(r.name for r in ROBOTS if r.robot_class == "arm")


@dataclass(frozen=True)
class ArmConfig(ReachConfig):
    """Task constants shared by every arm, frozen by the scratch calibration of
    docs/tasks.md (2026-12-21): the fields' meanings are ``ReachConfig``'s."""

    control_hz: float = 20.0
    horizon: int = 40  # control steps per episode (2 s at 20 Hz)
    tolerance: float = 0.10  # success radius, as a fraction of the chain's reach
    goal_spread: float = 0.6  # fraction of each chain joint's range around home
    min_goal_distance: float = 2.0  # tolerances


@dataclass(frozen=True, eq=False)
class ArmTask(ReachTask):
    """One arm's task: the gravity-on welded model plus the task constants."""

    @property
    def obs_dim(self) -> int:
        return 2 * self.body.n + TASK_FRAME

    @property
    def task_frame(self) -> tuple[int, int]:
        """``(start, stop)`` columns of the body-independent task frame."""
        return 2 * self.body.n, 2 * self.body.n + TASK_FRAME

    def observation(
        self, qpos: Array, qvel: Array, effector: Array, goal: Array, t: Any, xp: ModuleType
    ) -> Array:
        return observe(self, qpos, qvel, effector, goal, xp)  # a reach has no clock


DEFAULT_CONFIG = ArmConfig()
"""What ``make_task`` builds without a config; only the scratch calibration
(``scripts/calibrate.py --family arm``) replaces it, before any task is built."""


@functools.cache
def _make_task(name: str, config: ArmConfig) -> ArmTask:
    body = build_task_model(name, gravity=True)
    n_substeps = control_substeps(name, config.control_hz, body.model)
    return ArmTask(body, config, n_substeps)


def make_task(robot: str, config: ArmConfig | None = None) -> ArmTask:
    """The arm task of ``robot`` (one of ``ARMS``), built once per process and config."""
    name = get_robot(robot).name
    if name not in ARMS:
        raise ValueError(f"robot: the arm task is for the fixed-base arms {ARMS}, not {name!r}")
    return _make_task(name, config or DEFAULT_CONFIG)


def observe(
    task: ArmTask, qpos: Array, qvel: Array, effector: Array, goal: Array, xp: ModuleType = np
) -> Array:
    """Observations ``(B, 2n + 9)`` from ``qpos, qvel (B, n)``, ``effector, goal (B, 3)``:
    the reach task's ``(B, 2n + 6)`` and the goal in the base frame, over the reach."""
    b = task.body
    goal_in_base = ((goal - b.base_pos) @ b.base_rot) * (1.0 / b.reach)
    return xp.concatenate(
        [reach_observe(task, qpos, qvel, effector, goal, xp), goal_in_base], axis=-1
    )
