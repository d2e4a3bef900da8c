"""A body's reach-task model and the constants the task derives from it.

``build_task_model`` compiles the welded spec of ``welding.py`` (torque motors
turned into PD servos), splits the timestep where the stiffest servo needs it
(see ``_timestep_divisor``), and records ranges, the actuated chain to the end
effector, servo gains and the body's length scale. The model has no free or
ball joint, so ``nq == nv`` and a joint's qpos address equals its dof address.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from producers.embodiment.sim import welding
from producers.embodiment.sim.robots import Robot, get_robot

MAX_OMEGA_DT = 1.0  # the stiffest servo mode is resolved in at least ~6 steps per period


@dataclass(frozen=True, eq=False)
class TaskModel:
    """A welded body and its task constants.

    Shapes: ``n = model.nq = model.nv``, ``nu = model.nu``, ``k`` joint
    actuators, ``c`` of them on the end effector's chain. ``chain`` indexes
    the ``k`` joint actuators.
    """

    robot: Robot
    model: mujoco.MjModel
    home_qpos: np.ndarray  # (n,)
    joint_low: np.ndarray  # (n,) commandable range (see _effective_range)
    joint_high: np.ndarray  # (n,)
    target_low: np.ndarray  # (nu,) what action -1 means: a joint angle, or a raw ctrl
    target_high: np.ndarray  # (nu,)
    ctrl_scale: np.ndarray  # (nu,) ctrl = ctrl_scale * target
    home_action: np.ndarray  # (nu,) the normalised action that holds the home pose
    joint_actuators: np.ndarray  # (k,) actuator ids with a joint transmission
    actuator_joint: np.ndarray  # (k,) qpos/dof address each one drives
    coupling: np.ndarray  # (n, k) dq = coupling @ dq_actuated (joint equalities)
    stiffness: np.ndarray  # (k,) servo stiffness at the joint, N m / rad
    damping: np.ndarray  # (k,) servo kv plus joint damping, at the joint, N m s / rad
    inertia: np.ndarray  # (k,) inertia each joint actuator moves at home, kg m^2
    chain: np.ndarray  # (c,) the joint actuators whose joints carry the effector
    effector_site: int
    base_pos: np.ndarray  # (3,) welded root body
    base_rot: np.ndarray  # (3, 3) world-from-base rotation
    reach: float  # stretched length of the effector chain at home, metres
    timestep_divisor: int  # the model's own timestep is split this many times

    @property
    def n(self) -> int:
        return int(self.model.nq)

    @property
    def nu(self) -> int:
        return int(self.model.nu)


def _effective_range(model: mujoco.MjModel, home: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n,), (n,): joint range, narrowed to what the joint can be commanded to.

    The joint's own range if limited, intersected with a position servo's
    ``ctrlrange``; a range wider than a full turn (or none, for a hinge) is
    cut to the full turn around home, since angles a turn apart are the same
    pose and ranges like +-3 pi would only slow goals down.
    """
    low = np.where(model.jnt_limited, model.jnt_range[:, 0], -np.inf)
    high = np.where(model.jnt_limited, model.jnt_range[:, 1], np.inf)
    for a, j in zip(*welding.joint_actuators(model), strict=True):
        scale = welding.servo_scale(model, int(a))
        if scale is not None and model.actuator_ctrllimited[a]:
            lo, hi = sorted(model.actuator_ctrlrange[a] / scale)
            low[j], high[j] = max(low[j], lo), min(high[j], hi)
    for j in range(model.njnt):
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE and not np.isfinite(high[j] - low[j]):
            raise ValueError(
                f"joint {model.joint(j).name!r} is an unlimited slide; no range to normalise by"
            )
    centre = np.clip(home, low, high)
    turn = 2 * np.pi
    wide = high - low > turn
    start = np.maximum(low, np.minimum(centre - np.pi, high - turn))
    return np.where(wide, start, low), np.where(wide, start + turn, high)


def _timestep_divisor(inertia: np.ndarray, stiffness: np.ndarray, timestep: float) -> int:
    """Smallest split of the timestep that resolves the stiffest servo mode.

    Servo stiffness is integrated explicitly, so a mode with ``omega dt`` well
    above 1 chatters (unitree_z1's wrist: 4.7 at its own 2 ms, with zero
    armature, and the expert then fails). The task splits the model timestep
    into ``s`` equal steps with ``omega_max dt / s <= MAX_OMEGA_DT``, where
    ``omega_max^2`` is the largest eigenvalue of ``M_a^-1 K`` at home.
    """
    omega2 = float(np.linalg.eigvals(np.linalg.solve(inertia, np.diag(stiffness))).real.max())
    omega_dt = np.sqrt(max(omega2, 0.0)) * timestep
    return max(1, int(np.ceil(omega_dt / MAX_OMEGA_DT - 1e-9)))


def _ancestors(model: mujoco.MjModel, body: int) -> set[int]:
    out = set()
    while body > 0:
        out.add(body)
        body = int(model.body_parentid[body])
    return out


def _reach(model: mujoco.MjModel, data: mujoco.MjData, ancestors: set[int], site: int) -> float:
    joints = [j for j in range(model.njnt) if model.jnt_bodyid[j] in ancestors]
    points = [data.xanchor[j] for j in sorted(joints)] + [data.site_xpos[site]]
    return float(sum(np.linalg.norm(b - a) for a, b in zip(points[:-1], points[1:], strict=True)))


def _targets(
    robot: Robot, model: mujoco.MjModel, low: np.ndarray, high: np.ndarray, home: np.ndarray
):
    """Per-actuator target range, ctrl scale and home target, each ``(nu,)``."""
    ids, dofs = welding.joint_actuators(model)
    joint_of = dict(zip(ids.tolist(), dofs.tolist(), strict=True))
    t_low, t_high, scale, t_home = (np.empty(model.nu) for _ in range(4))
    for a in range(model.nu):
        name = model.actuator(a).name
        if a in joint_of:
            j = joint_of[a]
            servo = welding.servo_scale(model, a)
            if servo is None:
                raise ValueError(f"{robot.name}: actuator {name!r} is not a position servo")
            t_low[a], t_high[a], scale[a], t_home[a] = low[j], high[j], servo, home[j]
        elif model.actuator_ctrllimited[a]:
            # Tendon actuators (grippers) hold the middle of their ctrlrange.
            t_low[a], t_high[a] = model.actuator_ctrlrange[a]
            scale[a], t_home[a] = 1.0, model.actuator_ctrlrange[a].mean()
        else:
            raise ValueError(f"{robot.name}: actuator {name!r} has no range to normalise by")
    return t_low, t_high, scale, t_home


@functools.cache
def _build(name: str, gravity: bool = False) -> TaskModel:
    robot = get_robot(name)
    spec, home = welding.welded_spec(robot, gravity=gravity)
    welded = spec.compile()
    low, high = _effective_range(welded, home)
    home = np.clip(home, low, high)
    ids, dofs = welding.joint_actuators(welded)
    coupling = welding.coupling_matrix(welded, dofs, home)
    welding.motors_to_pd(spec, welded, np.diag(welding.actuated_inertia(welded, coupling, home)))
    model = spec.compile()
    inertia = welding.actuated_inertia(model, coupling, home)
    gear2 = model.actuator_gear[ids, 0] ** 2
    stiffness = -model.actuator_biasprm[ids, 1] * gear2
    damping = -model.actuator_biasprm[ids, 2] * gear2 + model.dof_damping[dofs]
    divisor = _timestep_divisor(inertia, stiffness, float(model.opt.timestep))
    model.opt.timestep /= divisor

    t_low, t_high, scale, t_home = _targets(robot, model, low, high, home)
    data = mujoco.MjData(model)
    data.qpos[:] = home
    mujoco.mj_kinematics(model, data)
    site = model.site(welding.EFFECTOR_SITE).id
    ancestors = _ancestors(model, int(model.site_bodyid[site]))
    carries = np.array([model.jnt_bodyid[j] in ancestors for j in range(model.njnt)], bool)
    chain = np.flatnonzero((coupling[carries] != 0).any(axis=0))
    if len(chain) == 0:
        raise ValueError(f"{robot.name}: no actuator moves the effector")
    root = next(b for b in ancestors if model.body_parentid[b] == 0)
    return TaskModel(
        robot=robot,
        model=model,
        home_qpos=home,
        joint_low=low,
        joint_high=high,
        target_low=t_low,
        target_high=t_high,
        ctrl_scale=scale,
        home_action=np.clip(2 * (t_home - t_low) / (t_high - t_low) - 1, -1.0, 1.0),
        joint_actuators=ids,
        actuator_joint=dofs,
        coupling=coupling,
        stiffness=stiffness,
        damping=damping,
        inertia=np.diag(inertia).copy(),
        chain=chain,
        effector_site=site,
        base_pos=data.xpos[root].copy(),
        base_rot=data.xmat[root].reshape(3, 3).copy(),
        reach=_reach(model, data, ancestors, site),
        timestep_divisor=divisor,
    )


def chain_configurations(
    body: TaskModel, rng: np.random.Generator, n: int, spread: float = 1.0
) -> np.ndarray:
    """``(n, nq)`` configurations: the chain's actuated joints uniform within
    ``spread`` of their range around home, coupled joints following them,
    every other joint at home."""
    joints = body.actuator_joint[body.chain]
    home = body.home_qpos[joints]
    drawn = rng.uniform(body.joint_low[joints], body.joint_high[joints], size=(n, len(joints)))
    qpos = body.home_qpos + (spread * (drawn - home)) @ body.coupling[:, body.chain].T
    return np.clip(qpos, body.joint_low, body.joint_high)


def effector_positions(body: TaskModel, qpos: np.ndarray) -> np.ndarray:
    """``(B, 3)`` effector positions by forward kinematics of ``qpos (B, nq)``."""
    data = mujoco.MjData(body.model)
    out = np.empty((len(qpos), 3))
    for i, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(body.model, data)
        out[i] = data.site_xpos[body.effector_site]
    return out


def build_task_model(robot: Robot | str, *, gravity: bool = False) -> TaskModel:
    """The welded task model of ``robot``, built once per process (treat as read-only);
    ``gravity`` keeps gravity on (the arm task's model; the reach task's has none)."""
    return _build(get_robot(robot).name, gravity)
