"""The locomotion task: a quadruped walks to a target on the floor (paper §4.5).

One definition for the seven quadrupeds and both backends. An episode starts at the
body's standing pose (its Menagerie ``home`` keyframe; anymal_c and anymal_b, which have
none, at ``qpos0``, legs straight) with zero velocity, on the Menagerie scene's flat floor with
gravity and contacts on. The target is ``target_distance`` away from the start in a
direction drawn uniformly on the circle. Every ``1 / control_hz`` seconds the policy
sees an observation and sends an action; after ``horizon`` control steps the episode
succeeds iff the base's horizontal distance to the target is within the body's
``success_radius`` = ``tolerance * standing height`` (v2; v1 had 0.25 m for every body)
and the body never fell: at no control step was the base lower than
``fall_height * standing height`` or tilted more than ``fall_tilt_deg`` from upright.

Action: one number in ``[-1, 1]`` per actuator, a joint position target over the
joint's commandable range: its own range, intersected with its servo's ctrlrange and
with ``+-action_window`` rad of the standing pose (anymal_c's knees would otherwise
span a full turn, and a unit of action would be six times coarser on it than on the
Unitree bodies). ``(q - mid) / half`` is the action that holds a joint where it is.

Observation (``2 nu + 14`` = 38 numbers, all normalised so bodies compare):
``[(q - mid) / half, qdot * control_dt / half, g_base, v_base / h, omega_base * control_dt,
R^T (target - base) / target_distance, sin(phase), cos(phase)]``: joints as in reach
(``nu`` each), the unit gravity vector in the base frame (3), the base's linear
velocity in the base frame in standing heights ``h`` per second (3), its angular
velocity in the base frame per control period (3), the target in the base frame (3),
and the gait clock, ``phase = 2 pi clock_hz t``, for a memoryless policy to imitate a
periodic expert (2).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from producers.embodiment.sim.robots import Robot, get_robot
from producers.embodiment.sim.rollout import Array, control_substeps
from producers.embodiment.tasks.floating import (
    FloatingTask,
    gravity_in_base,
    horizontal_distance,
    to_base,
)
from producers.embodiment.tasks.locomotion.body import LocomotionBody, build_body

#: Recorded in every experiment's protocol: bump it whenever a change here changes rows.
TASK_VERSION = "locomotion.v2"

QUADRUPEDS: tuple[str, ...] = (
    "go2",
    "unitree_a1",
    "unitree_go1",
    "anymal_c",
    "anymal_b",
    "spot",
    "google_barkour_vb",
)


@dataclass(frozen=True)
class LocomotionConfig:
    """Task constants shared by every body (module docstring; docs/locomotion.md)."""

    control_hz: float = 50.0
    horizon: int = 400  # control steps per episode: 8 s at 50 Hz
    target_distance: float = 1.0  # metres from the start, uniformly random direction
    tolerance: float = 0.4  # success radius in standing heights, horizontal (docs/tasks.md)
    fall_height: float = 0.5  # fraction of the standing base height
    fall_tilt_deg: float = 60.0  # degrees from upright
    action_window: float = 1.0  # rad either side of the standing pose (module docstring)
    clock_hz: float = 2.0  # gait clock of the observation

    def __post_init__(self) -> None:
        for name in ("control_hz", "target_distance", "tolerance", "action_window"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: must be positive, got {getattr(self, name)}")
        if self.horizon < 1:
            raise ValueError(f"horizon: must be at least 1, got {self.horizon}")
        if not 0 <= self.fall_height < 1:
            raise ValueError(f"fall_height: must be in [0, 1), got {self.fall_height}")
        if not 0 < self.fall_tilt_deg <= 180:
            raise ValueError(f"fall_tilt_deg: must be in (0, 180], got {self.fall_tilt_deg}")
        if self.clock_hz < 0:
            raise ValueError(f"clock_hz: must be non-negative, got {self.clock_hz}")


#: The DART noise of the task's demonstrations (std on every action, normalised units),
#: replacing the budget's ``demo_noise`` (``tasks.family``): 0, the clean expert. Frozen
#: 2026-12-22 on scratch runs alone (docs/tasks.md, "Quadrupeds (7)"): with the suite's
#: 0.1 the cloned trot stays at 1.00 on go2 at every radius the expert meets.
DEMO_NOISE = 0.0

#: The configuration ``make_task`` uses when given none (the frozen constants; the
#: scratch calibration, ``scripts/calibrate.py --family locomotion``, replaces it for its run).
DEFAULT_CONFIG = LocomotionConfig()


@dataclass(frozen=True, eq=False)
class LocomotionTask(FloatingTask[LocomotionBody, LocomotionConfig]):
    """One quadruped's locomotion task: its model plus the task constants."""

    @property
    def obs_dim(self) -> int:
        return 2 * self.body.nu + 14

    @property
    def success_radius(self) -> float:
        """Metres: ``tolerance`` standing heights (the success rule, module docstring)."""
        return self.config.tolerance * self.body.standing_height

    def distance(self, effector: Array, goal: Array, xp: ModuleType = np) -> Array:
        return horizontal_distance(effector, goal, xp)

    def observation(
        self, qpos: Array, qvel: Array, effector: Array, goal: Array, t: Any, xp: ModuleType
    ) -> Array:
        """Observations ``(B, obs_dim)`` from ``qpos (B, nq)``, ``qvel (B, nv)``, ``goal
        (B, 3)`` at control step ``t`` (module docstring; the effector is the base)."""
        b, c = self.body, self.config
        mid, half = 0.5 * (b.high + b.low), 0.5 * (b.high - b.low)
        quat = qpos[:, 3:7]
        phase = clock(self, t, xp) + xp.zeros(qpos.shape[:1])
        return xp.concatenate(
            [
                (qpos[:, b.joint_qpos] - mid) / half,
                qvel[:, b.joint_dof] * (self.control_dt / half),
                gravity_in_base(quat, xp),
                to_base(quat, qvel[:, 0:3], xp) / b.standing_height,
                qvel[:, 3:6] * self.control_dt,  # a free joint's angular velocity is in its frame
                to_base(quat, goal - qpos[:, 0:3], xp) / c.target_distance,
                xp.sin(phase)[:, None],
                xp.cos(phase)[:, None],
            ],
            axis=-1,
        )


@functools.cache
def _make_task(name: str, config: LocomotionConfig) -> LocomotionTask:
    if name not in QUADRUPEDS:
        raise ValueError(f"robot: {name!r} is not one of the locomotion bodies {QUADRUPEDS}")
    body = build_body(name, config.action_window)
    n_substeps = control_substeps(name, config.control_hz, body.model)
    return LocomotionTask(body, config, n_substeps)


def make_task(robot: Robot | str, config: LocomotionConfig | None = None) -> LocomotionTask:
    """The locomotion task of ``robot`` (one of ``QUADRUPEDS``), built once per process."""
    return _make_task(get_robot(robot).name, config or DEFAULT_CONFIG)


def clock(task: LocomotionTask, t: Any, xp: ModuleType = np) -> Any:
    """The gait clock's phase (rad) at control step ``t``."""
    return 2.0 * np.pi * task.config.clock_hz * task.control_dt * t


def sample_goals(task: LocomotionTask, rng: np.random.Generator, n: int) -> np.ndarray:
    """``(n, 3)`` targets on the floor, ``target_distance`` from the start in directions
    uniform on the circle."""
    if n < 0:
        raise ValueError(f"n: must be non-negative, got {n}")
    angle = rng.uniform(0.0, 2.0 * np.pi, size=n)
    start = task.body.home_qpos[:2]
    goals = np.zeros((n, 3))
    goals[:, 0] = start[0] + task.config.target_distance * np.cos(angle)
    goals[:, 1] = start[1] + task.config.target_distance * np.sin(angle)
    return goals


def skip_pairs(task: LocomotionTask) -> list[tuple[int, int]]:
    """``(observation column, actuator)``: each actuator skips from its own joint's
    normalised position (column ``a`` of the observation is actuator ``a``'s joint)."""
    return [(a, a) for a in range(task.action_dim)]
