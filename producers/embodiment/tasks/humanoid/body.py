"""A humanoid's or biped's stand-and-reach model: its Menagerie scene, servos and arm.

``build_body`` compiles the robot's own ``scene`` entry (floor, gravity, contacts, its
upstream primitive collision geometry, timestep), keeps the free joint, and:

* **Torque motors become PD servos** (unitree_h1, fourier_n1, toddlerbot_2xc/2xm; the
  other four already have Menagerie position servos, kept as they are). The law is
  ``tau = kp (q* - q) - kd qdot`` clipped to the motor's own torque range where it has
  one, written as a MuJoCo position actuator so it runs at the physics rate, with one
  stiffness for every joint of the body, ``kp = PD_STIFFNESS * M g h`` (``M`` the total
  mass, ``h`` the standing base height: the torque that tips the whole body over one
  radian, so the stance is stiff on any size of body; on g1, whose Menagerie servos
  are 500 N m/rad, ``M g h`` = 259) and ``kd = PD_DAMPING_S * kp``.
* **Feet that lost their collision meshes get boxes** (``FOOT_BOXES``: fourier_n1's
  ``*_foot_pitch_link``, toddlerbot's ``*_ankle_roll_link``; docs/tasks.md and
  /work/shared/menagerie/PROVENANCE.md). Each box's sole is at the floor at the home
  pose, centred under the foot body, ``FOOT_LENGTH x FOOT_WIDTH`` standing heights.
  The real soles are unknown here (their meshes are gone), so this is a documented
  approximation, not the upstream foot.
* The integrator is ``implicitfast`` (servo damping integrated implicitly).
* A site ``gate_base`` at the floating base's origin and ``gate_hand`` at the body's
  designated hand point (``sim.robots``: the left hand or most distal left-arm link).

The arm is the subtree above the hand that weighs under ``ARM_MASS`` of the body
(``_arm_chain``); the legs, waist, head and other arm are everything else and hold
the stance.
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

HAND_SITE = "gate_hand"
PD_STIFFNESS = 2.0  # kp in units of M g h per radian (module docstring)
PD_DAMPING_S = 0.05  # kd = PD_DAMPING_S * kp, seconds
FOOT_LENGTH = 0.30  # box foot, standing heights
FOOT_WIDTH = 0.12
FOOT_HEIGHT = 0.03
FOOT_FORWARD = 0.15  # the box centre sits this fraction of its length ahead of the body
ARM_MASS = 0.15  # the arm: the heaviest subtree above the hand under this mass fraction
FOOT_BOXES: dict[str, tuple[str, ...]] = {
    "fourier_n1": ("left_foot_pitch_link", "right_foot_pitch_link"),
    "toddlerbot_2xc": ("left_ankle_roll_link", "right_ankle_roll_link"),
    "toddlerbot_2xm": ("left_ankle_roll_link", "right_ankle_roll_link"),
}


@dataclass(frozen=True, eq=False)
class HumanoidBody(FloatingBody):
    """A humanoid on the floor: ``nu`` actuators, each driving one hinge."""

    stiffness: np.ndarray  # (nu,) servo stiffness at the joint, N m / rad
    arm: np.ndarray  # (c,) actuator ids of the hand's arm chain, base outwards
    effector_site: int  # the hand site
    base_site: int
    base_body: int
    reach: float  # shoulder to hand at home, metres (_build)


def _add_feet(
    spec: mujoco.MjSpec, model: mujoco.MjModel, home: np.ndarray, names: tuple[str, ...]
) -> None:
    data = floating.at_pose(model, home)
    h = float(home[2])
    half = np.array([FOOT_LENGTH, FOOT_WIDTH, FOOT_HEIGHT]) * h / 2
    for name in names:
        b = model.body(name).id
        rot = data.xmat[b].reshape(3, 3)
        # The box's centre in the world: under the body, its sole on the floor (z = 0),
        # shifted forward along the base's heading.
        centre = data.xpos[b].copy()
        heading = data.xmat[model.jnt_bodyid[0]].reshape(3, 3)[:, 0]
        centre[:2] += FOOT_FORWARD * 2 * half[0] * heading[:2] / np.linalg.norm(heading[:2])
        centre[2] = half[2]
        # Axis-aligned with the world at home (the foot lies flat there).
        world_quat = np.zeros(4)
        mujoco.mju_mat2Quat(world_quat, rot.T.flatten())  # body-from-world
        spec.body(name).add_geom(
            name=f"gate_{name}_sole",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=half,
            pos=rot.T @ (centre - data.xpos[b]),
            quat=world_quat,
            contype=1,
            conaffinity=1,
            mass=0.0,
            density=0.0,
            condim=3,
            priority=1,
            friction=[1.0, 0.005, 0.0001],
            group=3,
        )


def _arm_chain(model: mujoco.MjModel, hand_body: int, joint_of: np.ndarray) -> list[int]:
    """Actuators whose joints lie in the hand's arm (module docstring), by actuator id.

    The arm is the subtree of the highest ancestor of the hand that weighs under
    ``ARM_MASS`` of the whole body: the upper arm on every body here (an arm is 2-8 %
    of a humanoid's mass, a torso with two arms and a head far more). A subtree rather
    than the path to the hand, because toddlerbot drives its arm joints through gear
    bodies beside the arm links (joint equalities)."""
    total = float(model.body_subtreemass[1])
    top, b = hand_body, hand_body
    while b > 0 and float(model.body_subtreemass[b]) < ARM_MASS * total:
        top, b = b, int(model.body_parentid[b])
    inside = set()
    for x in range(1, model.nbody):
        y = x
        while y > 0 and y != top:
            y = int(model.body_parentid[y])
        if y == top:
            inside.add(x)
    return [a for a, j in enumerate(joint_of) if int(model.jnt_bodyid[j]) in inside]


@functools.cache
def _build(name: str, window: float, stance_window: float) -> HumanoidBody:
    robot, spec, first = floating.scene(name, "humanoid", "a humanoid or biped")
    home = welding.home_qpos_of(first)
    free = floating.free_joints(first)
    if len(free) != 1 or free[0] != 0:
        raise ValueError(f"{name}: expected one free joint, the first, found {free}")
    base = int(first.jnt_bodyid[0])
    mass = float(first.body_subtreemass[base])
    kp = PD_STIFFNESS * mass * 9.81 * float(home[2])
    floating.motors_to_pd(spec, first, kp, PD_DAMPING_S * kp)
    _add_feet(spec, first, home, FOOT_BOXES.get(name, ()))
    body_name, point = welding.effector_point(first, robot)
    spec.body(body_name).add_site(name=HAND_SITE, pos=point, size=[0.01, 0.01, 0.01])
    spec.body(first.body(base).name).add_site(name=BASE_SITE, size=[0.01, 0.01, 0.01])
    spec.option.integrator = int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
    for key in list(spec.keys):
        spec.delete(key)
    model = spec.compile()
    joint_of = floating.actuated_joints(name, model)
    hand_site = model.site(HAND_SITE).id
    arm = _arm_chain(model, int(model.site_bodyid[hand_site]), joint_of)
    if len(arm) < 2:
        raise ValueError(f"{name}: the hand's arm chain has {len(arm)} actuated joints")
    windows = [window if a in arm else stance_window for a in range(model.nu)]
    servos = floating.servo_fields(robot, model, home, joint_of, windows)
    gain, gear = model.actuator_gainprm[:, 0], model.actuator_gear[:, 0]
    stiff = np.array(
        [float(gain[a]) * float(s) * float(gear[a]) for a, s in enumerate(servos["ctrl_scale"])]
    )
    data = floating.at_pose(model, home)
    # The arm's length scale: the farthest arm joint (the shoulder) to the hand at home.
    hand = data.site_xpos[hand_site]
    reach = float(max(np.linalg.norm(data.xanchor[joint_of[a]] - hand) for a in arm))
    return HumanoidBody(
        **servos,
        stiffness=stiff,
        arm=np.asarray(arm, int),
        effector_site=hand_site,
        base_site=model.site(BASE_SITE).id,
        base_body=base,
        reach=reach,
    )


def build_body(robot: Robot | str, window: float, stance_window: float) -> HumanoidBody:
    """The stand-and-reach model of ``robot``, built once per process (treat as
    read-only); ``window`` (rad) bounds each arm joint's commandable range around home,
    ``stance_window`` every other joint's."""
    return _build(get_robot(robot).name, float(window), float(stance_window))
