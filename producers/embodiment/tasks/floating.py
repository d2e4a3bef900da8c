"""What the floating-base tasks share: a Menagerie body standing on its scene's floor.

The locomotion task (``tasks/locomotion``) and the humanoid task (``tasks/humanoid``)
both compile a robot's own ``scene`` entry with its free joint kept, drive each actuated
hinge through a position servo over a commandable range (one number in ``[-1, 1]`` per
actuator, a joint target), and fail an episode whose base falls: lower than
``fall_height`` of its standing height, or tilted more than ``fall_tilt_deg`` from
upright. This module is that common part, written once:

* the model's side: ``scene``, ``free_joints``, ``motors_to_pd``, ``actuated_joints``, ``at_pose``
  and ``servo_fields`` (the ``FloatingBody`` fields every such body has);
* the task's side: ``FloatingTask`` (``sim.rollout.TaskBase`` plus the standing pose's
  action and ctrl, the action map, the fall rule) and its array functions ``to_base``,
  ``gravity_in_base``, ``joints_to_action``, ``action_to_ctrl``, ``horizontal_distance``
  and ``fallen``, which
  take ``xp`` (``numpy`` or ``jax.numpy``) so both backends run the same arithmetic.

What differs (the observation, the goal, what success measures, a body's extra model
edits) stays in each task's own package.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any, Protocol, TypedDict, TypeVar

import mujoco
import numpy as np

from producers.embodiment.sim import welding
from producers.embodiment.sim.robots import Robot, get_robot
from producers.embodiment.sim.rollout import Array, TaskBase

BASE_SITE = "gate_base"  # a site at the floating base's origin
SCENE_ENTRY = "scene"  # the robot's Menagerie scene: the body on a flat floor


@dataclass(frozen=True, eq=False)
class FloatingBody:
    """A body on the floor with one free joint: ``nu`` actuators, each driving one hinge."""

    robot: Robot
    model: mujoco.MjModel
    home_qpos: np.ndarray  # (nq,) the standing pose: base position, quaternion, joints
    standing_height: float  # base height of home_qpos, metres
    joint_qpos: np.ndarray  # (nu,) qpos address of the joint each actuator drives
    joint_dof: np.ndarray  # (nu,) its dof address
    low: np.ndarray  # (nu,) commandable range of that joint: action -1
    high: np.ndarray  # (nu,) action +1
    ctrl_scale: np.ndarray  # (nu,) ctrl = ctrl_scale * joint target

    @property
    def nu(self) -> int:
        return int(self.model.nu)


class FloatingFields(TypedDict):
    """``FloatingBody``'s fields, as ``servo_fields`` returns them for a body's constructor."""

    robot: Robot
    model: mujoco.MjModel
    home_qpos: np.ndarray
    standing_height: float
    joint_qpos: np.ndarray
    joint_dof: np.ndarray
    low: np.ndarray
    high: np.ndarray
    ctrl_scale: np.ndarray


def scene_spec(robot: Robot) -> mujoco.MjSpec:
    """The robot's own Menagerie ``scene`` entry, uncompiled."""
    import mujoco_menagerie

    return mujoco_menagerie.get(robot.registry).spec(SCENE_ENTRY)


def scene(name: str, robot_class: str, kind: str) -> tuple[Robot, mujoco.MjSpec, mujoco.MjModel]:
    """``(robot, spec, model)``: the robot ``name``'s ``scene_spec`` and that spec compiled
    as it is; raises ValueError unless the robot is of ``robot_class`` (``kind``: what
    the message calls it)."""
    robot = get_robot(name)
    if robot.robot_class != robot_class:
        raise ValueError(f"robot: {name!r} is not {kind}")
    spec = scene_spec(robot)
    return robot, spec, spec.compile()


def free_joints(model: mujoco.MjModel) -> list[int]:
    """Ids of ``model``'s free joints."""
    return [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]


def motors_to_pd(spec: mujoco.MjSpec, model: mujoco.MjModel, kp: float, kd: float) -> None:
    """Rewrite every torque motor of ``model`` (compiled from ``spec``) as the PD law
    ``tau = kp (q* - q) - kd qdot`` at its joint (``kp`` N m / rad, ``kd`` N m s / rad,
    through the motor's gear), clipped to the motor's own torque range where it has one.
    It is a MuJoCo position actuator, so both backends evaluate it at every physics step."""
    for a in range(model.nu):
        if not welding.is_motor(model, a):
            continue
        act = spec.actuators[a]
        limited = bool(model.actuator_ctrllimited[a])
        torque = float(np.abs(model.actuator_ctrlrange[a]).max() * model.actuator_gainprm[a, 0])
        gear2 = float(model.actuator_gear[a, 0]) ** 2
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.gainprm[:3] = [kp / gear2, 0.0, 0.0]
        act.biasprm[:3] = [0.0, -kp / gear2, -kd / gear2]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        if limited:
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-torque, torque]


def actuated_joints(name: str, model: mujoco.MjModel) -> np.ndarray:
    """``(nu,)`` the joint each actuator drives; raises ValueError unless every one drives
    a joint."""
    if (model.actuator_trntype != mujoco.mjtTrn.mjTRN_JOINT).any():
        raise ValueError(f"{name}: every actuator must drive a joint")
    return model.actuator_trnid[:, 0].copy()


def at_pose(model: mujoco.MjModel, qpos: np.ndarray) -> mujoco.MjData:
    """Fresh data of ``model`` at ``qpos (nq,)``, its kinematics computed."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    return data


def servo_fields(
    robot: Robot,
    model: mujoco.MjModel,
    home: np.ndarray,
    joint_of: np.ndarray,
    windows: Sequence[float],
) -> FloatingFields:
    """The ``FloatingBody`` fields of ``model`` standing at ``home (nq,)``.

    Actuator ``a`` commands its joint ``joint_of[a]`` over the joint's range, intersected
    with its servo's ctrlrange (in joint units) and with ``+-windows[a]`` rad of the
    standing pose. Raises ValueError for an actuator that is not a position servo."""
    qadr, dadr = model.jnt_qposadr[joint_of], model.jnt_dofadr[joint_of]
    scale = np.empty(model.nu)
    low, high = np.empty(model.nu), np.empty(model.nu)
    for a, j in enumerate(joint_of):
        s = welding.servo_scale(model, a)
        if s is None:
            raise ValueError(f"{robot.name}: actuator {model.actuator(a).name!r} is not a servo")
        lo, hi = model.jnt_range[j] if model.jnt_limited[j] else (-np.inf, np.inf)
        if model.actuator_ctrllimited[a]:
            c_lo, c_hi = sorted(model.actuator_ctrlrange[a] / s)
            lo, hi = max(lo, c_lo), min(hi, c_hi)
        q, w = home[qadr[a]], windows[a]
        low[a], high[a], scale[a] = max(lo, q - w), min(hi, q + w), s
    return FloatingFields(
        robot=robot,
        model=model,
        home_qpos=home,
        standing_height=float(home[2]),
        joint_qpos=np.asarray(qadr, int),
        joint_dof=np.asarray(dadr, int),
        low=low,
        high=high,
        ctrl_scale=scale,
    )


class FloatingConfig(Protocol):
    """What ``FloatingTask`` reads of a task's constants."""

    @property
    def horizon(self) -> int: ...  # control steps per episode
    @property
    def fall_height(self) -> float: ...  # fraction of the standing base height
    @property
    def fall_tilt_deg(self) -> float: ...  # degrees from upright


BodyT = TypeVar("BodyT", bound=FloatingBody)
ConfigT = TypeVar("ConfigT", bound=FloatingConfig)


@dataclass(frozen=True, eq=False)
class FloatingTask(TaskBase[BodyT, ConfigT]):
    """One body's floating-base task: its model plus the task constants.

    A task subclasses it with its own body and config types and adds what differs:
    ``obs_dim``, ``success_radius``, ``observation`` and, where success is not the
    effector-goal distance, ``distance``."""

    @property
    def home_action(self) -> np.ndarray:
        """``(nu,)`` the action that holds the standing pose."""
        b = self.body
        return joints_to_action(self, b.home_qpos[b.joint_qpos][None], np)[0]

    @property
    def home_ctrl(self) -> np.ndarray:
        return action_to_ctrl(self, self.home_action[None], np)[0]

    @property
    def success_radius(self) -> float:
        """Metres: an episode succeeds if its final ``distance`` is within it."""
        raise NotImplementedError

    # The rest of the backends' side of the task (``sim.rollout.Task``).
    def action_to_ctrl(self, action: Array, xp: ModuleType = np) -> Array:
        return action_to_ctrl(self, action, xp)

    def fallen(self, qpos: Array, xp: ModuleType = np) -> Array:
        return fallen(self, qpos, xp)

    def is_success(self, final_distance: Array, fell: Array) -> Array:
        return (final_distance <= self.success_radius) & ~fell


AnyFloatingTask = FloatingTask[Any, Any]


def to_base(quat: Array, v: Array, xp: ModuleType = np) -> Array:
    """``R(quat)^T v``: world vectors ``v (..., 3)`` in the frame of unit quaternions
    ``quat (..., 4)`` (w, x, y, z)."""
    w, u = quat[..., :1], quat[..., 1:]
    return v + 2.0 * xp.cross(u, xp.cross(u, v) - w * v)


def gravity_in_base(quat: Array, xp: ModuleType = np) -> Array:
    """``(..., 3)`` the unit gravity direction seen from the base."""
    down = xp.zeros(quat.shape[:-1] + (3,)) + xp.asarray([0.0, 0.0, -1.0])
    return to_base(quat, down, xp)


def joints_to_action(task: AnyFloatingTask, q: Array, xp: ModuleType = np) -> Array:
    """Normalised actions ``(B, nu)`` for joint targets ``q (B, nu)`` (actuator order)."""
    b = task.body
    return xp.clip(2.0 * (q - b.low) / (b.high - b.low) - 1.0, -1.0, 1.0)


def action_to_ctrl(task: AnyFloatingTask, action: Array, xp: ModuleType = np) -> Array:
    """MuJoCo ``ctrl (B, nu)`` for normalised actions ``(B, nu)``, clipped to [-1, 1]."""
    b = task.body
    unit = 0.5 * (xp.clip(action, -1.0, 1.0) + 1.0)
    return (b.low + unit * (b.high - b.low)) * b.ctrl_scale


def horizontal_distance(effector: Array, goal: Array, xp: ModuleType = np) -> Array:
    """``(B,)`` distance on the floor plane between ``effector`` and ``goal (B, 3)``."""
    return xp.sqrt(xp.sum((effector[..., :2] - goal[..., :2]) ** 2, axis=-1))


def fallen(task: AnyFloatingTask, qpos: Array, xp: ModuleType = np) -> Array:
    """``(...)`` bool: base below ``fall_height`` of standing or tilted past
    ``fall_tilt_deg``, for ``qpos (..., nq)``."""
    c = task.config
    quat = qpos[..., 3:7]
    upright = 1.0 - 2.0 * (quat[..., 1] ** 2 + quat[..., 2] ** 2)  # R[2, 2], cos(tilt)
    low = qpos[..., 2] < c.fall_height * task.body.standing_height
    return low | (upright < np.cos(np.radians(c.fall_tilt_deg)))
