"""The humanoid task's demonstrator: balance on the ankles, damped-least-squares IK of
one arm, and a gravity lead.

Planning (MuJoCo C, numpy): for each goal, damped-least-squares IK of the arm's
actuated joints with the rest of the body where it comes to rest under this expert
with the arm at home (``settled_stand``: on the floor, the servos sagged, turned by
``lean`` about the ankles where the balance below holds it; joints that the arm drives through joint equalities moved with them),
from home, ``ik_iterations`` steps; then at the solution ``q*`` with zero velocity the
load each arm joint's servo must carry, ``g = qfrc_bias - qfrc_passive``, over the
servo's stiffness ``K`` is the lead ``g / K`` by which the command must exceed the joint
for the servo to hold ``q*`` (as ``tasks/arm/expert.py``).

Acting (numpy and jax.numpy alike), every control step:

* the arm: ``target = q + min(1, max_step / max|q* - q|) (q* - q) + g / K``;
* the ankles (actuated joints whose anchor is below ``ANKLE_HEIGHT`` standing heights
  at home): the standing pose plus a tilt feedback, ``a_j . (k_tilt theta + k_rate
  omega)`` for the base's tilt ``theta = (-R[1, 2], R[0, 2], 0)`` (small-angle rotation
  of the base's up axis) and angular velocity ``omega``, with ``a_j`` the joint's world
  axis at home: leaning forward, the ankles push the body back; the tilt it holds is
  ``lean``, the rotation about the ankles that centres the centre of mass over the
  feet at home, so the ankle command is ``a_j . (k_tilt (theta - lean) + k_rate omega
  - lean)``;
* every other actuator (legs, waist, head, the other arm) at the standing pose.

Deterministic: no randomness at all.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import mujoco
import numpy as np

from producers.embodiment.sim.rollout import Array, SimState, pytree_controller
from producers.embodiment.tasks.floating import joints_to_action
from producers.embodiment.tasks.humanoid.task import HumanoidTask, pose_qpos

__all__ = ["ExpertConfig", "HumanoidExpert", "ankle_axes", "plan", "solve_ik"]

SETTLED_S = 1.0  # seconds of standing that `settled_stand` simulates
SETTLE_S = 0.1  # seconds on the floor at the standing command before `lean` measures
ANKLE_HEIGHT = 0.2  # standing heights: an actuated joint anchored lower is an ankle


@dataclass(frozen=True)
class ExpertConfig:
    ik_iterations: int = 100
    ik_damping: float = 0.05  # metres: lambda of the damped least squares
    max_step: float = 0.15  # rad per control step the arm's command may lead the arm
    k_tilt: float = 1.0  # ankle command per radian of base tilt
    k_rate: float = 0.1  # ankle command per rad/s of base angular velocity (seconds)


def solve_ik(
    task: HumanoidTask, goals: np.ndarray, config: ExpertConfig, stand: np.ndarray | None = None
) -> np.ndarray:
    """``(B, c)`` arm joint configurations that put the hand on ``goals (B, 3)`` with the
    body at ``stand (nq,)`` (default: the standing pose)."""
    b, m = task.body, task.model
    data = mujoco.MjData(m)
    q0 = b.home_qpos[b.joint_qpos[b.arm]]
    lo, hi = b.low[b.arm], b.high[b.arm]
    cols = task.coupling[:, b.arm]  # (nv, c)
    jacp = np.zeros((3, m.nv))
    out = np.empty((len(goals), len(b.arm)))
    lam2 = config.ik_damping**2
    for i, goal in enumerate(np.asarray(goals, dtype=float)):
        q = q0.copy()
        for _ in range(config.ik_iterations):
            data.qpos[:] = pose_qpos(task, q, stand)
            mujoco.mj_kinematics(m, data)
            mujoco.mj_comPos(m, data)
            err = goal - data.site_xpos[b.effector_site]
            mujoco.mj_jacSite(m, data, jacp, None, b.effector_site)
            j = jacp @ cols
            dq = j.T @ np.linalg.solve(j @ j.T + lam2 * np.eye(3), err)
            q = np.clip(q + dq, lo, hi)
        out[i] = q
    return out


def gravity_lead(
    task: HumanoidTask, q_arm: np.ndarray, stand: np.ndarray | None = None
) -> np.ndarray:
    """``(B, c)`` command lead ``g / K`` that holds each arm configuration ``(B, c)``
    with the body at ``stand (nq,)`` (default: the standing pose)."""
    b, m = task.body, task.model
    data = mujoco.MjData(m)
    dofs = b.joint_dof[b.arm]
    lead = np.empty_like(np.asarray(q_arm, dtype=float))
    for i, q in enumerate(q_arm):
        data.qpos[:] = pose_qpos(task, q, stand)
        data.qvel[:] = 0.0
        mujoco.mj_forward(m, data)
        lead[i] = (data.qfrc_bias[dofs] - data.qfrc_passive[dofs]) / b.stiffness[b.arm]
    return lead


def ankle_axes(task: HumanoidTask) -> np.ndarray:
    """``(nu, 3)``: each ankle actuator's joint axis in the world at home, 0 elsewhere."""
    b, m = task.body, task.model
    data = mujoco.MjData(m)
    data.qpos[:] = b.home_qpos
    mujoco.mj_kinematics(m, data)
    axes = np.zeros((b.nu, 3))
    joints = m.actuator_trnid[:, 0]
    for a, j in enumerate(joints):
        if data.xanchor[j][2] < ANKLE_HEIGHT * b.standing_height and a not in b.arm:
            axes[a] = data.xaxis[j]
    return axes


def lean(task: HumanoidTask) -> np.ndarray:
    """``(3,)`` the small rotation of the whole body about its ankles that puts its
    centre of mass over the centre of its feet's contacts at home (the middle of their
    bounding box on the floor, after ``SETTLE_S`` at the standing command): the standing pose a real balance controller would hold,
    where the home keyframe leaves the centre of mass near a heel (unitree_h1)."""
    b, m = task.body, task.model
    data = mujoco.MjData(m)
    data.qpos[:] = b.home_qpos
    data.ctrl[:] = task.home_ctrl
    # Settle onto the floor (robotis_op3's qpos0 hovers 2 cm above it) for SETTLE_S.
    mujoco.mj_step(m, data, int(round(SETTLE_S / m.opt.timestep)))
    mujoco.mj_forward(m, data)
    points = np.array([c.pos for c in data.contact[: data.ncon]])
    if len(points) == 0:
        raise ValueError(f"{b.robot.name}: no contact with the floor at the standing pose")
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    com = data.subtree_com[b.base_body]
    height = float(com[2] - points[:, 2].mean())
    dx, dy = (centre - com)[:2]
    return np.array([-dy / height, dx / height, 0.0])


@pytree_controller(
    data_fields=("q_goal", "lead", "axes", "home", "lean"),
    meta_fields=("task", "max_step", "k_tilt", "k_rate"),
)
@dataclass(frozen=True, eq=False)
class HumanoidExpert:
    """Tracks planned arm configurations ``q_goal (B, c)`` with the gravity lead
    ``lead (B, c)``, the ankles balancing (module docstring)."""

    task: HumanoidTask
    q_goal: np.ndarray
    lead: np.ndarray
    axes: np.ndarray  # (nu, 3) ankle axes
    home: np.ndarray  # (nu,) standing joint targets
    lean: np.ndarray  # (3,) the body rotation that centres the centre of mass (`lean`)
    max_step: float
    k_tilt: float
    k_rate: float

    def __call__(self, obs: Array, state: SimState, xp: ModuleType) -> Array:
        return expert_action(self, state.qpos, state.qvel, xp)


def expert_action(e: HumanoidExpert, qpos: Array, qvel: Array, xp: ModuleType = np) -> Array:
    """Actions ``(B, nu)`` of the expert ``e`` at ``qpos (B, nq)``, ``qvel (B, nv)``."""
    b = e.task.body
    w, x, y, z = qpos[:, 3], qpos[:, 4], qpos[:, 5], qpos[:, 6]
    r02 = 2.0 * (x * z + w * y)  # R[0, 2]: the up axis leaning towards +x
    r12 = 2.0 * (y * z - w * x)  # R[1, 2]
    tilt = xp.stack([-r12, r02, 0.0 * r02], axis=-1)  # (B, 3) small-angle rotation
    rate = qvel[:, 3:6]  # body frame; near upright, the world's
    # Ankle command to hold the lean: -a.lean; about it, feedback on the tilt's error.
    balance = (e.k_tilt * (tilt - e.lean) + e.k_rate * rate - e.lean) @ e.axes.T  # (B, nu)
    joints = b.joint_qpos[b.arm]
    q = qpos[:, joints]
    gap = e.q_goal - q
    farthest = xp.max(xp.abs(gap), axis=-1, keepdims=True)
    step = xp.minimum(1.0, e.max_step / xp.maximum(farthest, 1e-12))
    arm_target = q + gap * step + e.lead
    select = np.zeros((len(b.arm), b.nu))
    select[np.arange(len(b.arm)), b.arm] = 1.0
    on_arm = select.sum(axis=0)
    target = (e.home + balance) * (1.0 - on_arm) + arm_target @ select
    return joints_to_action(e.task, target, xp)


def plan(
    task: HumanoidTask, goals: np.ndarray, config: ExpertConfig | None = None
) -> HumanoidExpert:
    """The expert for ``goals (B, 3)``: IK and the gravity lead now, the rest at run time."""
    config = config or ExpertConfig()
    stand, rotation = settled_stand(task, config)
    q = solve_ik(task, goals, config, stand)
    return _expert(task, config, q, gravity_lead(task, q, stand), rotation)


def _expert(
    task: HumanoidTask, config: ExpertConfig, q: np.ndarray, lead: np.ndarray, rotation: np.ndarray
) -> HumanoidExpert:
    b = task.body
    return HumanoidExpert(
        task,
        q,
        lead,
        ankle_axes(task),
        b.home_qpos[b.joint_qpos].copy(),
        rotation,
        config.max_step,
        config.k_tilt,
        config.k_rate,
    )


def settled_stand(task: HumanoidTask, config: ExpertConfig) -> tuple[np.ndarray, np.ndarray]:
    """``(nq,)`` where the body comes to rest under this expert with the arm at home
    after ``SETTLED_S`` from the start (MuJoCo C), and the ``lean (3,)`` it holds: the
    pose the arm's IK plans in, so that the drop onto the floor (robotis_op3's ``qpos0``
    hovers 2 cm above it), the servos' sag and the lean do not offset the hand."""
    b, m = task.body, task.model
    rotation = lean(task)
    home_arm = b.home_qpos[b.joint_qpos[b.arm]][None]
    hold = _expert(task, config, home_arm, gravity_lead(task, home_arm), rotation)
    data = mujoco.MjData(m)
    data.qpos[:] = b.home_qpos
    data.ctrl[:] = task.home_ctrl
    for _ in range(int(round(SETTLED_S / task.control_dt))):
        action = expert_action(hold, data.qpos[None], data.qvel[None])
        data.ctrl[:] = task.action_to_ctrl(action)[0]
        mujoco.mj_step(m, data, task.n_substeps)
    return data.qpos.copy(), rotation
