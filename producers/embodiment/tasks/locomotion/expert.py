"""The demonstrator: a trot in foot space, mapped to joint targets, steered to the target.

Each body has a nominal stance (joint angles ``q_nom``; the standing keyframe for the
Unitree bodies, knees bent for anymal_c whose ``qpos0`` has them straight) and, per leg,
the foot's position in the base frame there and the leg's 3x3 foot Jacobian ``J``
(finite differences of MuJoCo's forward kinematics, once, at planning time). At
control step ``t`` the gait clock of the observation gives the phase
``phi = 2 pi clock_hz t dt``; diagonal legs (FL with HR, FR with HL) take
``phi_leg = phi`` and ``phi + pi``. With the target ``d`` in the base's heading
frame (the horizontal offset turned by minus the base's yaw; v2: v1 used the full base
frame, whose pitch tilts a near target's x into z, and go2's trot stalled 0.19 m short
in 44% of episodes) the commanded velocity is

    v = d * min(v_max / |d|, 1 / settle)                 (m/s, horizontal)
    w = clip(k_yaw * heading, +-w_max)                   (rad/s)

(full speed far away, slowing in the last ``settle * v_max`` metres; ``heading`` the
angle that turns the target straight ahead or straight behind, whichever is nearer,
since the trot walks backwards as well as forwards and sideways worst), and each foot
follows, relative to its stance position ``r_leg``,

    dp_xy = -(L / 2) cos(phi_leg) + k_v (v_base - v),   L = (v + w x r_leg) / (2 clock_hz)
    dp_z  = lift max(0, sin(phi_leg)) - k_att (g_x x_leg + g_y y_leg)

so a foot swings forward in the air for half a period and slides back on the floor for
the other half at the commanded speed; ``k_v`` places the feet against the base's
velocity error (a Raibert-style term) and ``k_att`` lengthens the legs on the side the
base tips towards (``g`` the gravity vector in the base frame, ``x_leg, y_leg`` the
foot's stance position). Joint targets are ``q_nom + J^-1 dp`` per leg, blended from
the standing pose over the first ``ramp`` seconds. Within ``stop + stop_band`` of the
target the stride, turn and lift fade linearly to zero at ``stop``, and the body stands
on its stance (trotting in place drifts off the target again). Every term reads the current state,
so the expert corrects the perturbations of DART noise rather than replaying a
trajectory; it has no randomness. Per-body parameters live in ``gaits.json``, written
by ``python -m producers.embodiment.tasks.locomotion.search`` (docs/locomotion.md).
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass, fields
from pathlib import Path
from types import ModuleType

import mujoco
import numpy as np

from producers.embodiment.sim.rollout import Array, SimState, pytree_controller
from producers.embodiment.tasks.floating import gravity_in_base, joints_to_action
from producers.embodiment.tasks.locomotion.task import LocomotionTask, clock

GAITS_PATH = Path(__file__).with_name("gaits.json")
PHASE_OFFSETS = np.array([0.0, np.pi, np.pi, 0.0])  # FL, FR, HL, HR: a trot


@dataclass(frozen=True)
class GaitParams:
    """One body's gait (module docstring); lengths in metres, times in seconds."""

    v_max: float = 0.3  # m/s
    settle: float = 1.0  # s: v = d / settle near the target
    lift: float = 0.06  # swing foot height
    k_v: float = 0.05  # s: foot placement per m/s of velocity error
    k_att: float = 0.0  # m of leg length per unit of gravity tilt per m of lever
    k_yaw: float = 1.0  # 1/s: turn rate per rad of heading error
    w_max: float = 0.8  # rad/s: the largest turn rate
    knee_bend: float = 0.0  # rad: the stance bends hip flexion by this, the knee by twice
    ramp: float = 0.4  # s from the standing pose to the gait
    stop: float = 0.03  # m: inside this distance of the target the feet stand still
    stop_band: float = 0.07  # m over which the gait fades out before ``stop``

    def __post_init__(self) -> None:
        for f in fields(self):
            if not np.isfinite(getattr(self, f.name)):
                raise ValueError(f"{f.name}: must be finite, got {getattr(self, f.name)}")
        for name in ("v_max", "settle", "ramp", "stop_band"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: must be positive, got {getattr(self, name)}")


def load_gaits(path: Path = GAITS_PATH) -> dict[str, GaitParams]:
    """The cached per-body gaits (``{robot: GaitParams}``)."""
    raw = json.loads(path.read_text()) if path.exists() else {}
    return {name: GaitParams(**values["params"]) for name, values in raw.get("bodies", {}).items()}


@functools.cache
def gait_of(robot: str) -> GaitParams:
    """The body's cached gait, or the defaults where none is cached."""
    return load_gaits().get(robot, GaitParams())


def _foot_point(
    model: mujoco.MjModel, data: mujoco.MjData, leg_bodies: set[int]
) -> tuple[int, np.ndarray]:
    """(body, local position) of a leg's foot: its lowest sphere geom at the home pose."""
    spheres = [
        g
        for g in range(model.ngeom)
        if model.geom_bodyid[g] in leg_bodies and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
    ]
    if not spheres:
        raise ValueError("a leg has no sphere geom for a foot")
    g = min(spheres, key=lambda g: data.geom_xpos[g][2])
    return int(model.geom_bodyid[g]), model.geom_pos[g].copy()


def nominal_joints(task: LocomotionTask, params: GaitParams) -> np.ndarray:
    """``(nu,)`` the stance: home, with each leg's flexion and knee bent by ``knee_bend``
    (the knee twice, against the flexion, so the foot stays under the hip)."""
    b = task.body
    q = b.home_qpos[b.joint_qpos].copy()
    sign = np.where(np.arange(4) < 2, 1.0, -1.0)  # front and hind legs mirror (anymal_c)
    q[b.legs[:, 1]] += sign * params.knee_bend
    q[b.legs[:, 2]] -= 2 * sign * params.knee_bend
    return q


def _base_frame_feet(task: LocomotionTask, q: np.ndarray, feet) -> np.ndarray:
    b, m = task.body, task.model
    data = mujoco.MjData(m)
    data.qpos[:] = b.home_qpos
    data.qpos[b.joint_qpos] = q
    mujoco.mj_kinematics(m, data)
    rot, origin = data.xmat[b.base_body].reshape(3, 3), data.xpos[b.base_body]
    out = np.empty((4, 3))
    for i, (body, local) in enumerate(feet):
        world = data.xpos[body] + data.xmat[body].reshape(3, 3) @ local
        out[i] = rot.T @ (world - origin)
    return out


@functools.cache
def leg_geometry(
    task: LocomotionTask, params: GaitParams
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``q_nom (nu,)``, stance feet ``(4, 3)`` in the base frame, inverse Jacobians ``(4, 3, 3)``."""
    b, m = task.body, task.model
    data = mujoco.MjData(m)
    data.qpos[:] = b.home_qpos
    mujoco.mj_kinematics(m, data)
    feet = []
    for leg in b.legs:
        bodies = {int(m.jnt_bodyid[m.actuator_trnid[a, 0]]) for a in leg}
        bodies |= {c for c in range(m.nbody) if int(m.body_parentid[c]) in bodies}
        feet.append(_foot_point(m, data, bodies))
    q_nom = nominal_joints(task, params)
    stance = _base_frame_feet(task, q_nom, feet)
    inverse = np.empty((4, 3, 3))
    eps = 1e-5
    for i, leg in enumerate(b.legs):
        jac = np.empty((3, 3))
        for k, a in enumerate(leg):
            dq = np.zeros(b.nu)
            dq[a] = eps
            jac[:, k] = (_base_frame_feet(task, q_nom + dq, feet)[i] - stance[i]) / eps
        inverse[i] = np.linalg.inv(jac)
    return q_nom, stance, inverse


@pytree_controller(
    data_fields=("q_home", "q_nom", "stance", "inverse"), meta_fields=("task", "params")
)
@dataclass(frozen=True, eq=False)
class TrotExpert:
    """The trot of the module docstring for one body: a backend controller."""

    task: LocomotionTask
    params: GaitParams
    q_home: np.ndarray  # (nu,)
    q_nom: np.ndarray  # (nu,)
    stance: np.ndarray  # (4, 3) base-frame feet at q_nom
    inverse: np.ndarray  # (4, 3, 3) inverse foot Jacobians at q_nom

    def __call__(self, obs: Array, state: SimState, xp: ModuleType) -> Array:
        return trot_action(self, state.qpos, state.qvel, state.goal, state.t, xp)


def trot_action(
    expert: TrotExpert, qpos: Array, qvel: Array, goal: Array, t: Array, xp: ModuleType = np
) -> Array:
    """Actions ``(B, nu)`` for ``qpos (B, nq)``, ``qvel (B, nv)``, ``goal (B, 3)`` at step ``t``."""
    task, p = expert.task, expert.params
    b = task.body
    quat = qpos[:, 3:7]
    d = heading_frame(quat, goal[:, :2] - qpos[:, 0:2], xp)
    dist = xp.sqrt(xp.sum(d**2, axis=-1, keepdims=True))
    v_cmd = d * xp.minimum(p.v_max / xp.maximum(dist, 1e-9), 1.0 / p.settle)
    v_base = heading_frame(quat, qvel[:, 0:2], xp)
    g = gravity_in_base(quat, xp)
    # Turn so that the target lies ahead or behind, whichever is nearer.
    heading = xp.arctan2(d[:, 1] * xp.sign(d[:, 0] + 1e-9), xp.abs(d[:, 0]))
    # Near the target the gait fades out and the body stands: trotting in place drifts.
    gait = xp.clip((dist - p.stop) / p.stop_band, 0.0, 1.0)  # (B, 1)
    w = (xp.clip(p.k_yaw * heading, -p.w_max, p.w_max)[:, None] * gait)[:, :, None]
    feet = xp.asarray(expert.stance[:, :2])  # (4, 2)
    turn = xp.stack([-feet[:, 1], feet[:, 0]], axis=-1)[None] * w  # omega x r, (B, 4, 2)
    phase = clock(task, t, xp) + xp.asarray(PHASE_OFFSETS)  # (4,)
    stride = (gait * v_cmd)[:, None, :] + turn
    stride = stride / (2.0 * task.config.clock_hz)  # (B, 4, 2)
    swing = -0.5 * xp.cos(phase)[None, :, None] * stride
    place = p.k_v * (v_base - v_cmd)[:, None, :]
    tilt = g[:, None, 0] * expert.stance[None, :, 0] + g[:, None, 1] * expert.stance[None, :, 1]
    lift = p.lift * gait * xp.maximum(xp.sin(phase), 0.0)[None, :] - p.k_att * tilt  # (B, 4)
    dp = xp.concatenate([swing + place, lift[:, :, None]], axis=-1)  # (B, 4, 3)
    dq = xp.einsum("lij,blj->bli", xp.asarray(expert.inverse), dp)  # (B, 4, 3)
    q = xp.zeros((qpos.shape[0], b.nu)) + xp.asarray(expert.q_nom)
    q = q + _scatter(dq, b.legs, b.nu, xp)
    blend = xp.minimum(task.control_dt * t / p.ramp, 1.0)
    q = expert.q_home + blend * (q - expert.q_home)
    return joints_to_action(task, q, xp)


def heading_frame(quat: Array, v: Array, xp: ModuleType = np) -> Array:
    """``(B, 2)`` horizontal world vectors ``v (B, 2)`` in the base's heading frame: rotated
    by minus the base's yaw only, so a pitched base still sees a target on the floor at
    its horizontal distance (the full base frame tilts a near target's x into z)."""
    w, x, y, z = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
    yaw = xp.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y**2 + z**2))
    c, s = xp.cos(yaw), xp.sin(yaw)
    return xp.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1]], axis=-1)


def _scatter(per_leg: Array, legs: np.ndarray, nu: int, xp: ModuleType) -> Array:
    """``(B, nu)`` from ``(B, 4, 3)`` laid out by ``legs (4, 3)`` actuator ids."""
    select = np.zeros((12, nu))
    select[np.arange(12), legs.reshape(-1)] = 1.0
    return per_leg.reshape(per_leg.shape[0], 12) @ select


def make_expert(task: LocomotionTask, params: GaitParams) -> TrotExpert:
    """The trot with ``params`` on ``task``'s body."""
    q_nom, stance, inverse = leg_geometry(task, params)
    b = task.body
    return TrotExpert(task, params, b.home_qpos[b.joint_qpos].copy(), q_nom, stance, inverse)


def plan(task: LocomotionTask, goals: np.ndarray, params: GaitParams | None = None) -> TrotExpert:
    """The expert for ``goals (B, 3)``: the body's cached gait (the goals are read at run
    time from the state, so one expert serves any batch)."""
    goals = np.asarray(goals, dtype=float)
    if goals.ndim != 2 or goals.shape[1] != 3:
        raise ValueError(f"goals: expected shape (B, 3), got {goals.shape}")
    return make_expert(task, params or gait_of(task.robot.name))
