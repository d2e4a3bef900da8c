"""A quadruped's locomotion model: its Menagerie scene (floor, gravity, contacts) and legs.

``build_body`` compiles the robot's own ``scene`` entry (its floor, its keyframe, its
upstream collision geometry, timestep and integrator), adds a site ``gate_base`` at the
floating base's origin (the task's "effector": success measures where the base is),
and records each leg's actuators and every actuated joint's commandable range.

The PD layer. go2's Menagerie actuators are torque motors (gain 1, ctrl in N m); the
other six bodies have position servos (unitree_a1, unitree_go1, anymal_c, anymal_b:
kp = 100 N m / rad; spot 500 with kd 40; google_barkour_vb 50 with kd 0.5, +-18 N m),
used as they are. So that an action is a joint position target through each robot's
own actuators for all seven, go2's motors
are rewritten as ``tau = kp (q* - q) - kd qdot``, clipped to the motor's own torque
range (``forcerange`` = its ctrlrange: +-23.7 N m hip and thigh, +-45.43 N m calf),
with ``kp = PD_KP``, ``kd = PD_KD``: the gains of the Menagerie's own Unitree servos
(a1, go1: kp 100, no actuator damping, the joint's own damping 2 N m s / rad doing
that work). It is written as a MuJoCo position actuator, so it is evaluated at every
physics substep (2 ms), by MuJoCo C and by MJX alike, never held over a 20 ms control
period: with leg inertias of ~0.05 kg m^2 a kp = 100 loop has ``omega ~ 45 rad/s``,
``omega T ~ 0.9`` at the control period, where a torque held constant for T lags by
most of a radian of phase and rings; at the substep it is 0.09, as a motor driver
(kHz) would run it.

google_barkour_vb's feet. The Menagerie copy here is mesh-stripped
(``MENAGERIE_ROOT``'s PROVENANCE.md): every barkour geom was a mesh, so the model has
no collision geometry and falls through the floor. ``_foot_spheres`` gives it the one
thing the task needs, a collision sphere at each of its four ``foot_*`` sites (the
upstream foot frames, at the tip of each lower leg), radius ``FOOT_RADIUS`` = 0.0175 m:
the height of those sites above the floor at its ``home`` keyframe, so the standing
pose stands on them; friction 0.8, its own ``bkvb/foot`` class's. Nothing else of
barkour collides (legs and torso pass through the floor), which the fall rule covers:
a base that low has fallen. Only bodies with no collision geom at all get feet.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from producers.embodiment.sim import welding
from producers.embodiment.sim.robots import Robot, get_robot
from producers.embodiment.tasks import floating
from producers.embodiment.tasks.floating import BASE_SITE, FloatingBody

PD_KP = 100.0  # N m / rad, go2's PD layer (module docstring)
PD_KD = 0.0  # N m s / rad on top of the joint's own damping
FOOT_RADIUS = 0.0175  # m, google_barkour_vb's added foot spheres (module docstring)
FOOT_FRICTION = 0.8  # its bkvb/foot class's sliding friction


@dataclass(frozen=True, eq=False)
class LocomotionBody(FloatingBody):
    """A quadruped on the floor. ``k = nu = 12`` actuators, each driving one hinge.

    Legs are ordered front-left, front-right, hind-left, hind-right in the base frame
    (x forward, y left), each leg's actuators from the base outwards (hip abduction,
    hip flexion, knee).
    """

    legs: np.ndarray  # (4, 3) actuator ids, rows FL, FR, HL, HR
    effector_site: int  # the base site
    base_body: int


def _foot_spheres(spec: mujoco.MjSpec, model: mujoco.MjModel, base: int) -> int:
    """Collision spheres at the ``foot_*`` sites of a robot with no collision geom of its
    own (module docstring); returns how many were added (0 for every other body)."""
    robot_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0]
    if robot_geoms:
        return 0
    feet = [s for s in range(model.nsite) if model.site(s).name.startswith("foot")]
    if len(feet) != 4:
        raise ValueError(
            f"expected four foot sites on a body with no collision geoms, got {len(feet)}"
        )
    for s in feet:
        body = spec.body(model.body(int(model.site_bodyid[s])).name)
        body.add_geom(
            name=f"gate_{model.site(s).name}",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[FOOT_RADIUS, 0.0, 0.0],
            pos=model.site_pos[s].copy(),
            friction=[FOOT_FRICTION, 0.02, 0.01],
            contype=1,
            conaffinity=1,
            condim=3,
            rgba=[0.23, 0.38, 0.71, 1.0],
        )
    return len(feet)


def _legs(model: mujoco.MjModel, data: mujoco.MjData, base: int, joint_of: np.ndarray):
    """(4, 3) actuator ids by leg (FL, FR, HL, HR), each from the base outwards."""
    by_root: dict[int, list[int]] = {}
    for a, j in enumerate(joint_of):
        b = int(model.jnt_bodyid[j])
        while int(model.body_parentid[b]) != base:
            b = int(model.body_parentid[b])
        by_root.setdefault(b, []).append(a)
    if len(by_root) != 4 or any(len(v) != 3 for v in by_root.values()):
        raise ValueError("expected four legs of three actuated joints each")
    rot = data.xmat[base].reshape(3, 3)
    order = {}
    for root, acts in by_root.items():
        x, y, _ = rot.T @ (data.xpos[root] - data.xpos[base])
        order[(0 if x > 0 else 2) + (0 if y > 0 else 1)] = sorted(
            acts, key=lambda a: _depth(model, int(model.jnt_bodyid[joint_of[a]]))
        )
    if sorted(order) != [0, 1, 2, 3]:
        raise ValueError("legs do not sit one per quadrant of the base")
    return np.array([order[i] for i in range(4)], int)


def _depth(model: mujoco.MjModel, body: int) -> int:
    depth = 0
    while body > 0:
        body, depth = int(model.body_parentid[body]), depth + 1
    return depth


@functools.cache
def _build(name: str, window: float) -> LocomotionBody:
    robot, spec, first = floating.scene(name, "quadruped", "a quadruped")
    home = welding.home_qpos_of(first)
    free = floating.free_joints(first)
    if len(free) != 1:
        raise ValueError(f"{name}: expected one free joint, found {len(free)}")
    base = int(first.jnt_bodyid[free[0]])
    floating.motors_to_pd(spec, first, PD_KP, PD_KD)
    _foot_spheres(spec, first, base)
    spec.body(first.body(base).name).add_site(name=BASE_SITE, size=[0.01, 0.01, 0.01])
    model = spec.compile()
    joint_of = floating.actuated_joints(name, model)
    return LocomotionBody(
        **floating.servo_fields(robot, model, home, joint_of, [window] * model.nu),
        legs=_legs(model, floating.at_pose(model, home), base, joint_of),
        effector_site=model.site(BASE_SITE).id,
        base_body=base,
    )


def build_body(robot: Robot | str, window: float) -> LocomotionBody:
    """The locomotion model of ``robot``, built once per process (treat as read-only);
    ``window`` (rad) bounds each joint's commandable range around the standing pose."""
    return _build(get_robot(robot).name, float(window))
