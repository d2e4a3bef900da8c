"""The humanoid task: stand and reach, for the 8 humanoids and bipeds (issue 22).

One definition for both backends. An episode starts at the body's standing pose (its
Menagerie ``home``/``stand`` keyframe; robotis_op3, which has none, at ``qpos0``) with
zero velocity, on the Menagerie scene's floor with gravity and contacts on (the model
of ``humanoid.body``: torque motors as PD servos, box soles for the feet whose
collision meshes were stripped). The goal is a point for the left hand, drawn from
the arm's reachable workspace in front of the body (``sample_goals``). Every
``1 / control_hz`` seconds the policy sees an observation and sends an action.

**Success rule.** After ``horizon`` control steps the episode succeeds iff the hand is
within ``tolerance * reach`` of the goal (``reach``: shoulder to hand at home) and the
body never fell: at no control step was the base lower than ``fall_height`` of its
standing height or tilted more than ``fall_tilt_deg`` from upright. Balance matters:
the arm's swing and load move the centre of mass, and the policy commands every joint,
the legs included, so a policy that does not hold the stance falls.

**Observation** (``2 nu + 16`` numbers, the last 9 a body-independent task frame)::

    [(q - mid) / half, qdot * control_dt / half,                       joints (2 nu)
     g_base, omega_base * control_dt, (z - h) / h,                     balance (7)
     R^T (goal - hand) / reach, R^T (hand - base) / reach,
     R^T (goal - base) / reach]                                        task frame (9)

``g_base`` is the unit gravity vector in the base frame, ``R`` the base's world
rotation, ``h`` the standing height. **Action**: one number in ``[-1, 1]`` per
actuator, a joint position target over the joint's commandable range (its range,
its servo's ctrlrange and ``+-action_window`` of the standing pose for the arm's joints,
``+-stance_window`` for every other joint), as in locomotion. The stance's window is
narrow because standing needs little travel (the expert's ankle feedback moves a few
hundredths of a radian) and a unit of action error then costs the balance less.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import mujoco
import numpy as np

from producers.embodiment.sim import welding
from producers.embodiment.sim.robots import ROBOTS, Robot, get_robot
from producers.embodiment.sim.rollout import Array, control_substeps
from producers.embodiment.tasks.floating import FloatingTask, gravity_in_base, to_base
from producers.embodiment.tasks.humanoid.body import HumanoidBody, build_body

#: Recorded in every experiment's protocol: bump it whenever a change here changes rows.
TASK_VERSION = "humanoid.v1"
TASK_FRAME = 9  # the task frame's width: the last columns of the observation
HUMANOIDS: tuple[str, ...] = tuple(r.name for r in ROBOTS if r.robot_class == "humanoid")
_GOAL_TRIES = 200  # draws per goal before the sampler gives up


@dataclass(frozen=True)
class HumanoidConfig:
    """Task constants shared by every body, frozen by the scratch calibration of
    docs/tasks.md (2026-12-22): ``horizon`` 30, ``tolerance`` 0.12, ``goal_spread``
    1.0, ``stance_window`` 0.25 rad; the rest as first set."""

    control_hz: float = 20.0
    horizon: int = 30  # control steps per episode: 1.5 s at 20 Hz
    tolerance: float = 0.12  # success radius, a fraction of the arm's reach
    goal_spread: float = 1.0  # fraction of each arm joint's commandable range around home
    min_goal_distance: float = 2.0  # tolerances from the home hand
    fall_height: float = 0.8  # fraction of the standing base height
    fall_tilt_deg: float = 30.0  # degrees from upright
    action_window: float = 1.0  # rad either side of the standing pose: the arm's joints
    stance_window: float = 0.25  # rad either side of the standing pose: every other joint

    def __post_init__(self) -> None:
        for name in ("control_hz", "tolerance", "goal_spread", "action_window", "stance_window"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: must be positive, got {getattr(self, name)}")
        if self.horizon < 1:
            raise ValueError(f"horizon: must be at least 1, got {self.horizon}")
        if self.min_goal_distance < 0:
            raise ValueError(
                f"min_goal_distance: must be non-negative, got {self.min_goal_distance}"
            )
        if not 0 <= self.fall_height < 1:
            raise ValueError(f"fall_height: must be in [0, 1), got {self.fall_height}")
        if not 0 < self.fall_tilt_deg <= 180:
            raise ValueError(f"fall_tilt_deg: must be in (0, 180], got {self.fall_tilt_deg}")


@dataclass(frozen=True, eq=False)
class HumanoidTask(FloatingTask[HumanoidBody, HumanoidConfig]):
    """One body's stand-and-reach task: its model plus the task constants."""

    coupling: np.ndarray  # (nv, nu) joint motion per actuated joint motion at home

    @property
    def obs_dim(self) -> int:
        return 2 * self.body.nu + 7 + TASK_FRAME

    @property
    def task_frame(self) -> tuple[int, int]:
        """``(start, stop)`` columns of the body-independent task frame."""
        return self.obs_dim - TASK_FRAME, self.obs_dim

    @property
    def tolerance_m(self) -> float:
        """The success radius in metres."""
        return self.config.tolerance * self.body.reach

    success_radius = tolerance_m

    def observation(
        self, qpos: Array, qvel: Array, hand: Array, goal: Array, t: Any, xp: ModuleType
    ) -> Array:
        """Observations ``(B, obs_dim)`` from ``qpos (B, nq)``, ``qvel (B, nv)``, the hand
        and goal ``(B, 3)`` (module docstring; a stand-and-reach has no clock)."""
        b = self.body
        mid, half = 0.5 * (b.high + b.low), 0.5 * (b.high - b.low)
        quat, base = qpos[:, 3:7], qpos[:, 0:3]
        h, r = b.standing_height, 1.0 / b.reach
        return xp.concatenate(
            [
                (qpos[:, b.joint_qpos] - mid) / half,
                qvel[:, b.joint_dof] * (self.control_dt / half),
                gravity_in_base(quat, xp),
                qvel[:, 3:6] * self.control_dt,  # a free joint's angular velocity is in its frame
                (qpos[:, 2:3] - h) / h,
                to_base(quat, goal - hand, xp) * r,
                to_base(quat, hand - base, xp) * r,
                to_base(quat, goal - base, xp) * r,
            ],
            axis=-1,
        )


DEFAULT_CONFIG = HumanoidConfig()
"""What ``make_task`` builds without a config; only the scratch calibration
(``scripts/calibrate.py --family humanoid``) replaces it, before any task is built."""


@functools.cache
def _make_task(name: str, config: HumanoidConfig) -> HumanoidTask:
    body = build_body(name, config.action_window, config.stance_window)
    n_substeps = control_substeps(name, config.control_hz, body.model)
    coupling = welding.coupling_matrix(body.model, body.joint_dof, body.home_qpos)
    return HumanoidTask(body, config, n_substeps, coupling)


def make_task(robot: Robot | str, config: HumanoidConfig | None = None) -> HumanoidTask:
    """The stand-and-reach task of ``robot`` (one of ``HUMANOIDS``), built once per
    process and config."""
    name = get_robot(robot).name
    if name not in HUMANOIDS:
        raise ValueError(f"robot: the humanoid task is for {HUMANOIDS}, not {name!r}")
    return _make_task(name, config or DEFAULT_CONFIG)


def pose_qpos(task: HumanoidTask, q_arm: np.ndarray, stand: np.ndarray | None = None) -> np.ndarray:
    """``(nq,)`` the standing pose (or ``stand (nq,)``) with the arm's actuated joints at
    ``q_arm (c,)``, the joints they drive through joint equalities moved with them
    (``coupling``)."""
    b = task.body
    qpos = (b.home_qpos if stand is None else stand).copy()
    dq = np.zeros(b.nu)
    dq[b.arm] = q_arm - qpos[b.joint_qpos[b.arm]]
    # Past the free joint (7 qpos, 6 dofs) every joint is a hinge: qpos = dof + 1.
    qpos[7:] += (task.coupling @ dq)[6:]
    return qpos


def _arm_touches(model: mujoco.MjModel, data: mujoco.MjData, arm_bodies: set[int]) -> bool:
    for c in data.contact[: data.ncon]:
        if {int(model.geom_bodyid[c.geom1]), int(model.geom_bodyid[c.geom2])} & arm_bodies:
            return True
    return False


def arm_bodies(task: HumanoidTask) -> set[int]:
    """Bodies moved by the arm's joints (the arm links, the hand)."""
    m, b = task.model, task.body
    moved = np.abs(task.coupling[:, b.arm]).sum(axis=1) > 0
    roots = {int(m.dof_bodyid[d]) for d in np.nonzero(moved)[0]}
    out = set()
    for x in range(1, m.nbody):
        y = x
        while y > 0 and y not in roots:
            y = int(m.body_parentid[y])
        if y in roots:
            out.add(x)
    return out


def sample_goals(task: HumanoidTask, rng: np.random.Generator, n: int) -> np.ndarray:
    """``(n, 3)`` hand goals: the arm's actuated joints uniform within ``goal_spread`` of
    their commandable range around home (the rest of the body at home), through forward
    kinematics; a draw is redrawn if the goal is behind the base, nearer than
    ``min_goal_distance`` tolerances to the home hand, or the pose puts the arm in
    contact with anything (the floor, the body)."""
    if n < 0:
        raise ValueError(f"n: must be non-negative, got {n}")
    b, c, m = task.body, task.config, task.model
    data = mujoco.MjData(m)
    data.qpos[:] = b.home_qpos
    mujoco.mj_kinematics(m, data)
    home_hand = data.site_xpos[b.effector_site].copy()
    base = b.home_qpos[0:3]
    heading = data.xmat[b.base_body].reshape(3, 3)
    q0 = b.home_qpos[b.joint_qpos[b.arm]]
    lo, hi = b.low[b.arm], b.high[b.arm]
    lo, hi = (
        np.maximum(lo, q0 - c.goal_spread * (hi - lo) / 2),
        np.minimum(hi, q0 + c.goal_spread * (hi - lo) / 2),
    )
    touching = arm_bodies(task)
    goals = np.zeros((n, 3))
    for i in range(n):
        for _ in range(_GOAL_TRIES):
            data.qpos[:] = pose_qpos(task, rng.uniform(lo, hi))
            mujoco.mj_forward(m, data)
            hand = data.site_xpos[b.effector_site].copy()
            ahead = float((heading.T @ (hand - base))[0]) > 0.0
            far = np.linalg.norm(hand - home_hand) >= c.min_goal_distance * task.tolerance_m
            if ahead and far and not _arm_touches(m, data, touching):
                goals[i] = hand
                break
        else:
            raise ValueError(
                f"goal_spread: no valid goal in {_GOAL_TRIES} draws on {b.robot.name!r}"
            )
    return goals


def skip_pairs(task: HumanoidTask) -> list[tuple[int, int]]:
    """``(observation column, actuator)``: each actuator skips from its own joint's
    normalised position (column ``a`` of the observation is actuator ``a``'s joint)."""
    return [(a, a) for a in range(task.action_dim)]
