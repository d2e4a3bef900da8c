"""Edits that turn a robot's own ``MjSpec`` into its reach-task model.

* The base is welded: a free joint is deleted (the root body keeps the pose of
  the home keyframe), and stanford_tidybot's planar base joints and their
  actuators are deleted too, so every body reaches from a fixed base.
* Keyframes are dropped (their qpos no longer fits); the home pose is
  returned separately.
* Contacts are off twice over (``contype = conaffinity = 0`` on every geom and
  the contact disable flag), and gravity is off: reaching then measures the
  body's kinematics and servos, not whether its servos can hold it up. The
  arm task (``tasks/arm``) passes ``gravity=True``: the same edits with
  gravity on, so the body's own actuators hold it up.
* The integrator is ``implicitfast`` for every body, which integrates servo
  damping implicitly and so keeps stiff position loops stable. The friction
  cone is pyramidal: with no contacts it changes nothing, and MJX's elliptic
  solver path fails on a model with frictionloss but no contacts.
* A site ``gate_effector`` marks the designated end-effector point.
* ``motors_to_pd`` turns a torque motor into the PD law
  ``tau = kp (q* - q) - kd qdot`` clipped to the motor's own torque limit,
  written as a MuJoCo position actuator so that both backends integrate it at
  the physics rate; ``kp = I w^2``, ``kd = 2 zeta I w`` with ``I`` the inertia
  the joint moves at home, ``w = 2 pi PD_FREQUENCY_HZ`` and ``zeta = 1``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from producers.embodiment.sim.robots import Robot, load_model, load_spec

EFFECTOR_SITE = "gate_effector"
PD_FREQUENCY_HZ = 5.0
PD_DAMPING_RATIO = 1.0
_HOME_KEYS = ("home", "stand")
_HINGE_OR_SLIDE = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))


def home_qpos_of(model: mujoco.MjModel) -> np.ndarray:
    """qpos of the home keyframe (``home``/``stand``, else the first), else ``qpos0``."""
    names = [model.key(i).name for i in range(model.nkey)]
    for key in _HOME_KEYS:
        if key in names:
            return model.key_qpos[names.index(key)].copy()
    if model.nkey:
        return model.key_qpos[0].copy()
    return model.qpos0.copy()


def removed_joints(model: mujoco.MjModel, robot: Robot) -> list[int]:
    """Joint ids of the base: a free joint, or a mobile base's root joints."""
    free = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
    if robot.base_type != "mobile_wheeled":
        return free
    roots = {b for b in range(1, model.nbody) if model.body_parentid[b] == 0}
    return free + [j for j in range(model.njnt) if model.jnt_bodyid[j] in roots and j not in free]


def _weld_base(
    spec: mujoco.MjSpec, model: mujoco.MjModel, removed: list[int], home: np.ndarray
) -> None:
    for j in removed:
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            body = spec.body(model.body(model.jnt_bodyid[j]).name)
            adr = model.jnt_qposadr[j]
            body.pos = home[adr : adr + 3]
            body.quat = home[adr + 3 : adr + 7]
    # spec.actuators and spec.joints list elements in compiled-id order.
    doomed = [
        spec.actuators[a]
        for a in range(model.nu)
        if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
        and model.actuator_trnid[a, 0] in removed
    ]
    for element in doomed + [spec.joints[j] for j in removed]:
        spec.delete(element)


def effector_point(model: mujoco.MjModel, robot: Robot) -> tuple[str, np.ndarray]:
    """(body name, position in that body's frame) of the designated effector."""
    eff = robot.effector
    if eff.kind == "site":
        s = model.site(eff.name).id
        return model.body(model.site_bodyid[s]).name, model.site_pos[s].copy()
    if eff.kind == "geom":
        g = model.geom(eff.name).id
        return model.body(model.geom_bodyid[g]).name, model.geom_pos[g].copy()
    body = model.body(eff.name).id
    if eff.kind == "body":
        return eff.name, model.body_ipos[body].copy()
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == body and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE:
            return eff.name, model.geom_pos[g].copy()
    raise ValueError(f"effector: body {eff.name!r} of {robot.name!r} has no sphere geom")


def welded_spec(robot: Robot, *, gravity: bool = False) -> tuple[mujoco.MjSpec, np.ndarray]:
    """The edited spec (motors not yet converted) and the home qpos ``(n,)``; gravity is
    disabled unless ``gravity``."""
    original = load_model(robot)
    home_full = home_qpos_of(original)
    removed = removed_joints(original, robot)
    spec = load_spec(robot)
    _weld_base(spec, original, removed, home_full)
    for key in list(spec.keys):
        spec.delete(key)
    for geom in spec.geoms:
        geom.contype = 0
        geom.conaffinity = 0
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    if gravity:
        # Menagerie marks some arms' links gravity-compensated (agilex_piper, i2rt_yam): a
        # passive force no real arm has; with it off, the body's own actuators hold it up.
        for body in spec.bodies:
            body.gravcomp = 0.0
    else:
        spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
    spec.option.integrator = int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
    spec.option.cone = int(mujoco.mjtCone.mjCONE_PYRAMIDAL)
    body_name, point = effector_point(original, robot)
    spec.body(body_name).add_site(name=EFFECTOR_SITE, pos=point, size=[0.01, 0.01, 0.01])
    kept = [j for j in range(original.njnt) if j not in removed]
    if any(int(original.jnt_type[j]) not in _HINGE_OR_SLIDE for j in kept):
        raise ValueError(f"{robot.name}: a ball joint survived welding; the task needs nq == nv")
    return spec, home_full[original.jnt_qposadr[kept]]


def joint_actuators(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """(k,) ids of actuators with a joint transmission, (k,) the dof each drives."""
    ids = np.array(
        [a for a in range(model.nu) if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT], int
    )
    joints = model.jnt_dofadr[model.actuator_trnid[ids, 0]] if len(ids) else np.zeros(0, int)
    return ids, np.asarray(joints, int)


def is_motor(model: mujoco.MjModel, a: int) -> bool:
    """A plain torque motor: fixed gain, no bias, no activation dynamics."""
    return bool(
        model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
        and model.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
        and model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE
        and model.actuator_dyntype[a] == mujoco.mjtDyn.mjDYN_NONE
    )


def servo_scale(model: mujoco.MjModel, a: int) -> float | None:
    """ctrl per radian of joint target for a position servo, else None."""
    gain, bias = model.actuator_gainprm[a, 0], model.actuator_biasprm[a, 1]
    servo = model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE and bias < 0 < gain
    # Equilibrium of gain * ctrl + bias * length (length = gear * q) is ctrl = -bias / gain * gear * q.
    return float(-bias / gain * model.actuator_gear[a, 0]) if servo else None


def motors_to_pd(spec: mujoco.MjSpec, model: mujoco.MjModel, inertia: np.ndarray) -> None:
    """Rewrite every torque motor of ``model`` (compiled from ``spec``) as the PD law.

    ``inertia (k,)`` is the inertia each joint actuator moves, in
    ``joint_actuators`` order.
    """
    omega = 2 * np.pi * PD_FREQUENCY_HZ
    for a, i in zip(joint_actuators(model)[0], inertia, strict=True):
        if not is_motor(model, int(a)):
            continue
        act = spec.actuators[int(a)]
        gear2 = float(model.actuator_gear[a, 0]) ** 2
        kp, kd = i * omega**2 / gear2, 2 * PD_DAMPING_RATIO * i * omega / gear2
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.gainprm[:3] = [kp, 0.0, 0.0]
        act.biasprm[:3] = [0.0, -kp, -kd]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        if model.actuator_ctrllimited[a]:
            torque = float(np.abs(model.actuator_ctrlrange[a]).max() * model.actuator_gainprm[a, 0])
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-torque, torque]
        else:
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE


def coupling_matrix(model: mujoco.MjModel, actuated_dofs: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(n, k): how each actuated joint moves every joint, linearised at ``q``.

    Joint equalities ``q1 - q1_0 = poly(q2 - q2_0)`` carry an actuated joint's
    motion to the joints it drives (toddlerbot's gear drives); chains of them
    are followed to a fixed point. Connect and weld equalities are not joint
    maps and are left to the physics.
    """
    n, k = model.nv, len(actuated_dofs)
    c = np.zeros((n, k))
    c[actuated_dofs, np.arange(k)] = 1.0
    links = []
    for e in range(model.neq):
        if model.eq_type[e] != mujoco.mjtEq.mjEQ_JOINT or model.eq_obj2id[e] < 0:
            continue
        j1, j2 = model.jnt_dofadr[model.eq_obj1id[e]], model.jnt_dofadr[model.eq_obj2id[e]]
        x = q[j2] - model.qpos0[j2]
        poly = model.eq_data[e, :5]
        slope = poly[1] + 2 * poly[2] * x + 3 * poly[3] * x**2 + 4 * poly[4] * x**3
        links.append((j1, j2, slope))
    for _ in range(len(links) + 1):
        before = c.copy()
        for j1, j2, slope in links:
            if not c[j1].any() and c[j2].any():
                c[j1] = slope * c[j2]
            elif not c[j2].any() and c[j1].any() and slope != 0.0:
                c[j2] = c[j1] / slope
        if np.array_equal(before, c):
            break
    return c


def actuated_inertia(model: mujoco.MjModel, coupling: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(k, k) ``coupling^T M(q) coupling``: the inertia seen by the actuated joints."""
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    return coupling.T @ full @ coupling
