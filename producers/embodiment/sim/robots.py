"""The 29 bodies of the benchmark (paper Table 1) and how to load them.

Models are compiled through the ``mujoco_menagerie`` package, which downloads
them on first use or, where ``MENAGERIE_ROOT`` is set, reads them from that
folder (``$MENAGERIE_ROOT/<registry name>/<entry>.xml``). Nothing here knows a
file path: users with internet get the real models, offline machines the
local copy.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

if TYPE_CHECKING:
    import mujoco

RobotClass = Literal["arm", "quadruped", "humanoid"]
BaseType = Literal["fixed", "mobile_wheeled", "legged_quadruped", "legged_biped"]
EffectorKind = Literal["site", "geom", "sphere", "body"]

BASE_TYPES: tuple[BaseType, ...] = ("fixed", "mobile_wheeled", "legged_quadruped", "legged_biped")


@dataclass(frozen=True)
class Effector:
    """The point the reach task moves to the goal.

    ``kind`` says how ``name`` is read: ``site`` a named site, ``geom`` the
    centre of a named geom, ``sphere`` the centre of the first sphere geom of
    the named body (quadruped feet are often unnamed spheres), ``body`` the
    named body's centre of mass (distal to the body's own joint, so that joint
    still moves the point).
    """

    kind: EffectorKind
    name: str


@dataclass(frozen=True)
class Robot:
    """One body of the suite, as named in ``menagerie/robots.json``."""

    name: str
    registry: str
    robot_class: RobotClass
    model_entry: str
    effector: Effector
    base_type: BaseType


def _arm(name: str, registry: str, entry: str, kind: EffectorKind, effector: str) -> Robot:
    return Robot(name, registry, "arm", entry, Effector(kind, effector), "fixed")


def _quadruped(name: str, registry: str, entry: str, kind: EffectorKind, foot: str) -> Robot:
    return Robot(name, registry, "quadruped", entry, Effector(kind, foot), "legged_quadruped")


def _humanoid(name: str, registry: str, entry: str, kind: EffectorKind, hand: str) -> Robot:
    return Robot(name, registry, "humanoid", entry, Effector(kind, hand), "legged_biped")


# Arms: the flange/attachment or gripper site where the model has one, else
# the last link before the fingers. Quadrupeds: the front-left foot.
# Humanoids: the left hand, or the most distal left-arm link where the model
# has no hand (unitree_h1 ends at the forearm, whose end carries a sphere).
ROBOTS: tuple[Robot, ...] = (
    _arm("panda", "franka_emika_panda", "panda", "body", "hand"),
    _arm("ur5e", "universal_robots_ur5e", "ur5e", "site", "attachment_site"),
    _arm("ur10e", "universal_robots_ur10e", "ur10e", "site", "attachment_site"),
    _arm("kinova_gen3", "kinova_gen3", "gen3", "site", "pinch_site"),
    _arm("kuka_iiwa_14", "kuka_iiwa_14", "iiwa14", "site", "attachment_site"),
    _arm("sawyer", "rethink_robotics_sawyer", "sawyer", "site", "attachment_site"),
    _arm("franka_fr3", "franka_fr3", "fr3", "site", "attachment_site"),
    _arm("franka_fr3_v2", "franka_fr3_v2", "fr3v2", "body", "fr3v2_link8"),
    _arm("unitree_z1", "unitree_z1", "z1", "body", "link06"),
    _arm("ufactory_lite6", "ufactory_lite6", "lite6", "site", "attachment_site"),
    _arm("agilex_piper", "agilex_piper", "piper", "body", "link6"),
    _arm("i2rt_yam", "i2rt_yam", "yam", "site", "tcp_site"),
    Robot(
        "stanford_tidybot",
        "stanford_tidybot",
        "arm",
        "tidybot",
        Effector("site", "pinch_site"),
        "mobile_wheeled",
    ),
    _arm("robotstudio_so101", "robotstudio_so101", "so101", "site", "gripperframe"),
    _quadruped("go2", "unitree_go2", "go2", "geom", "FL"),
    _quadruped("unitree_a1", "unitree_a1", "a1", "sphere", "FL_calf"),
    _quadruped("unitree_go1", "unitree_go1", "go1", "site", "FL"),
    _quadruped("anymal_b", "anybotics_anymal_b", "anymal_b", "sphere", "LF_SHANK"),
    _quadruped("anymal_c", "anybotics_anymal_c", "anymal_c", "sphere", "LF_SHANK"),
    _quadruped("spot", "boston_dynamics_spot", "spot", "geom", "FL"),
    _quadruped("google_barkour_vb", "google_barkour_vb", "barkour_vb", "site", "foot_front_left"),
    _humanoid("g1", "unitree_g1", "g1", "body", "left_wrist_yaw_link"),
    _humanoid("unitree_h1", "unitree_h1", "h1", "sphere", "left_elbow_link"),
    _humanoid(
        "apptronik_apollo", "apptronik_apollo", "apptronik_apollo", "body", "l_wrist_pitch_link"
    ),
    _humanoid("booster_t1", "booster_t1", "t1", "body", "left_hand_link"),
    _humanoid("robotis_op3", "robotis_op3", "op3", "body", "l_el_link"),
    _humanoid("toddlerbot_2xc", "toddlerbot_2xc", "toddlerbot_2xc", "site", "left_hand_center"),
    _humanoid("toddlerbot_2xm", "toddlerbot_2xm", "toddlerbot_2xm", "site", "left_hand_center"),
    _humanoid("fourier_n1", "fourier_n1", "n1", "body", "left_end_effector_link"),
)

ROBOT_NAMES: tuple[str, ...] = tuple(r.name for r in ROBOTS)
_BY_NAME = {r.name: r for r in ROBOTS}


class UnknownRobot(KeyError):
    """Raised for a robot name that is not in the suite."""


def get_robot(robot: Robot | str) -> Robot:
    """The suite entry for ``robot`` (a short name or a ``Robot``)."""
    if isinstance(robot, Robot):
        return robot
    try:
        return _BY_NAME[robot]
    except KeyError:
        raise UnknownRobot(f"robot: {robot!r} is not one of the 29 bodies {ROBOT_NAMES}") from None


def _menagerie_robot(robot: Robot):  # -> mujoco_menagerie.Robot
    import mujoco_menagerie

    return mujoco_menagerie.get(robot.registry)


@functools.cache
def _load_model(name: str) -> mujoco.MjModel:
    robot = get_robot(name)
    return _menagerie_robot(robot).model(robot.model_entry)


def load_model(robot: Robot | str) -> mujoco.MjModel:
    """The robot's default model entry, compiled once per process.

    The returned model is shared: treat it as read-only (copy it with
    ``copy.copy`` before changing options).
    """
    return _load_model(get_robot(robot).name)


def load_spec(robot: Robot | str) -> mujoco.MjSpec:
    """A fresh, editable ``MjSpec`` of the robot's default model entry."""
    r = get_robot(robot)
    return _menagerie_robot(r).spec(r.model_entry)
