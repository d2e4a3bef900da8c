"""The 13 morphology features of paper section 3.1, computed from the MjModel.

Nine scalars and a four-way base-type one-hot; formulas in ``docs/features.md``.
Quantities the models do not state (payload, joint speed) are derived from what
they do state, on the welded task model of ``task_model.py`` (same bodies,
joints, masses and actuators; torque motors carry their torque limit over):

* ``tau_a``, the torque limit of joint actuator ``a``: the joint's
  ``actfrcrange`` if limited, else the actuator's ``forcerange`` times its
  gear, else (a servo with no stated limit) its stiffness times half the
  joint range, the torque at the largest error it is usually asked to hold.
* ``I_a``: the inertia the actuated joint moves at home, ``C^T M C``.

Normalisation is the z-score over the 29 bodies (population standard
deviation; a constant column becomes 0), and morphology distance is the
Euclidean distance between z-scored vectors.

Run ``python -m producers.embodiment.sim.features --markdown`` for the table.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial import ConvexHull

from producers.embodiment.sim.robots import BASE_TYPES, ROBOTS, Robot, get_robot, load_model
from producers.embodiment.sim.task_model import (
    TaskModel,
    build_task_model,
    chain_configurations,
    effector_positions,
)

SCALAR_FEATURES: tuple[str, ...] = (
    "dof",
    "total_mass",
    "max_payload",
    "action_dim",
    "sensor_modalities",
    "chain_depth",
    "workspace_volume",
    "max_joint_velocity",
    "actuation_frequency",
)
FEATURE_NAMES: tuple[str, ...] = SCALAR_FEATURES + tuple(f"base_{b}" for b in BASE_TYPES)
WORKSPACE_SAMPLES = 2000
WORKSPACE_SEED = 0

_MODALITY_OF_SENSOR = {
    **dict.fromkeys(
        (
            "ACCELEROMETER",
            "VELOCIMETER",
            "GYRO",
            "FRAMEPOS",
            "FRAMEQUAT",
            "FRAMEXAXIS",
            "FRAMEYAXIS",
            "FRAMEZAXIS",
            "FRAMELINVEL",
            "FRAMEANGVEL",
            "FRAMELINACC",
            "FRAMEANGACC",
            "SUBTREECOM",
            "SUBTREELINVEL",
            "SUBTREEANGMOM",
        ),
        "inertial",
    ),
    "MAGNETOMETER": "magnetic",
    "FORCE": "force_torque",
    "TORQUE": "force_torque",
    "TOUCH": "touch",
    "CONTACT": "touch",
    "TACTILE": "touch",
    "RANGEFINDER": "range",
    "CAMPROJECTION": "vision",
}


def sensor_modalities(model: mujoco.MjModel) -> set[str]:
    """Modalities a body senses: joint proprioception always (the encoders its
    actuated joints imply), ``vision`` if it has a camera, and the group of each
    declared sensor type (joint and actuator sensors are proprioception)."""
    found = {"proprioception"}
    if model.ncam > 0:
        found.add("vision")
    for t in model.sensor_type:
        name = mujoco.mjtSensor(int(t)).name.removeprefix("mjSENS_")
        found.add(_MODALITY_OF_SENSOR.get(name, "proprioception"))
    return found


def chain_depth(model: mujoco.MjModel) -> int:
    """The most non-free joints on any path from the world to a body."""
    depth = np.zeros(model.nbody, int)
    for b in range(1, model.nbody):  # parents precede children
        own = sum(
            1
            for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b])
            if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE
        )
        depth[b] = depth[model.body_parentid[b]] + own
    return int(depth.max())


def torque_limits(body: TaskModel) -> np.ndarray:
    """``(k,)`` ``tau_a`` of every joint actuator (module docstring)."""
    m = body.model
    out = np.empty(len(body.joint_actuators))
    for i, (a, dof) in enumerate(zip(body.joint_actuators, body.actuator_joint, strict=True)):
        joint = m.dof_jntid[dof]
        if m.jnt_actfrclimited[joint]:
            out[i] = np.abs(m.jnt_actfrcrange[joint]).max()
        elif m.actuator_forcelimited[a]:
            out[i] = np.abs(m.actuator_forcerange[a]).max() * abs(m.actuator_gear[a, 0])
        else:
            out[i] = body.stiffness[i] * 0.5 * (body.joint_high[dof] - body.joint_low[dof])
    return out


def max_payload(body: TaskModel, gravity: float) -> float:
    """Largest point mass at the effector every chain joint can hold, kg.

    At home, worst-case orientation: joint ``a`` must bear the effector load
    with lever ``|J_ee C e_a|`` plus the chain's own weight, ``sum_b m_b
    |J_b C e_a|`` over body centres of mass ``b``. The payload is
    ``min_a (tau_a - g self_a) / (g lever_a)``, floored at 0.
    """
    m = body.model
    data = mujoco.MjData(m)
    data.qpos[:] = body.home_qpos
    mujoco.mj_kinematics(m, data)
    mujoco.mj_comPos(m, data)
    coupling = body.coupling[:, body.chain]
    jac = np.empty((3, m.nv))
    mujoco.mj_jacSite(m, data, jac, None, body.effector_site)
    lever = np.linalg.norm(jac @ coupling, axis=0)
    self_load = np.zeros(len(body.chain))
    for b in range(1, m.nbody):
        mujoco.mj_jacBodyCom(m, data, jac, None, b)
        self_load += m.body_mass[b] * np.linalg.norm(jac @ coupling, axis=0)
    tau = torque_limits(body)[body.chain]
    moving = lever > 1e-9
    spare = (tau[moving] - gravity * self_load[moving]) / (gravity * lever[moving])
    return float(max(0.0, spare.min()))


def max_joint_velocity(body: TaskModel) -> float:
    """``max_a sqrt(tau_a span_a / I_a)``, rad/s: the speed a joint reaches by
    accelerating its load at peak torque over half its range (and braking over
    the other half)."""
    span = body.joint_high[body.actuator_joint] - body.joint_low[body.actuator_joint]
    return float(np.sqrt(torque_limits(body) * span / body.inertia).max())


def workspace_volume(
    body: TaskModel, *, samples: int = WORKSPACE_SAMPLES, seed: int = WORKSPACE_SEED
) -> float:
    """Convex-hull volume of the effector over ``samples`` chain configurations, m^3."""
    qpos = chain_configurations(body, np.random.default_rng(seed), samples)
    return float(ConvexHull(effector_positions(body, qpos)).volume)


@dataclass(frozen=True)
class MorphologyFeatures:
    """One body's 13 raw features, in ``FEATURE_NAMES`` order."""

    robot: str
    values: np.ndarray  # (13,)

    def as_dict(self) -> dict[str, float]:
        return {name: float(v) for name, v in zip(FEATURE_NAMES, self.values, strict=True)}


def morphology_features(robot: Robot | str) -> MorphologyFeatures:
    """The 13 raw features of ``robot``."""
    r = get_robot(robot)
    model = load_model(r)
    body = build_task_model(r)
    free = int(np.sum(model.jnt_type == mujoco.mjtJoint.mjJNT_FREE))
    scalars = [
        model.nv - 6 * free,
        float(model.body_mass.sum()),
        max_payload(body, float(np.linalg.norm(model.opt.gravity))),
        model.nu,
        len(sensor_modalities(model)),
        chain_depth(model),
        workspace_volume(body),
        max_joint_velocity(body),
        1.0 / float(model.opt.timestep),
    ]
    one_hot = [float(r.base_type == b) for b in BASE_TYPES]
    return MorphologyFeatures(r.name, np.array(scalars + one_hot, dtype=float))


def feature_table(robots: Sequence[Robot | str] = ROBOTS) -> np.ndarray:
    """``(R, 13)`` raw features, rows in ``robots`` order."""
    return np.stack([morphology_features(r).values for r in robots])


@dataclass(frozen=True)
class Normalisation:
    """Suite statistics: ``z = (x - mean) / std``, with ``std = 0`` columns sent to 0."""

    mean: np.ndarray  # (13,)
    std: np.ndarray  # (13,) population standard deviation

    def apply(self, x: np.ndarray) -> np.ndarray:
        """z-scores of ``x (..., 13)``."""
        safe = np.where(self.std > 0, self.std, 1.0)
        return np.where(self.std > 0, (np.asarray(x) - self.mean) / safe, 0.0)


def fit_normalisation(table: np.ndarray) -> Normalisation:
    """z-score statistics of a ``(R, 13)`` feature table (``R >= 2``)."""
    table = np.asarray(table, dtype=float)
    if table.ndim != 2 or table.shape[1] != len(FEATURE_NAMES) or table.shape[0] < 2:
        raise ValueError(f"table: expected shape (R >= 2, {len(FEATURE_NAMES)}), got {table.shape}")
    if not np.isfinite(table).all():
        raise ValueError("table: features must be finite")
    return Normalisation(mean=table.mean(axis=0), std=table.std(axis=0))


def morphology_distance(a: np.ndarray, b: np.ndarray, normalisation: Normalisation) -> float:
    """Euclidean distance between the z-scored feature vectors ``a, b (13,)``."""
    return float(np.linalg.norm(normalisation.apply(a) - normalisation.apply(b)))


def distance_matrix(table: np.ndarray) -> np.ndarray:
    """``(R, R)`` morphology distances within a ``(R, 13)`` table, normalised over it."""
    z = fit_normalisation(table).apply(table)
    return np.linalg.norm(z[:, None, :] - z[None, :, :], axis=-1)


def markdown_table(robots: Sequence[Robot | str] = ROBOTS) -> str:
    """The raw feature table as GitHub markdown."""
    rows = [get_robot(r) for r in robots]
    table = feature_table(rows)
    head = "| robot | class | " + " | ".join(FEATURE_NAMES) + " |"
    rule = "|" + "---|" * (len(FEATURE_NAMES) + 2)
    lines = [head, rule]
    for r, values in zip(rows, table, strict=True):
        cells = [f"{v:.4g}" for v in values]
        lines.append(f"| {r.name} | {r.robot_class} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def normalisation_markdown(robots: Sequence[Robot | str] = ROBOTS) -> str:
    """The suite's z-score statistics as GitHub markdown."""
    norm = fit_normalisation(feature_table(robots))
    lines = [
        "| statistic | " + " | ".join(FEATURE_NAMES) + " |",
        "|" + "---|" * (len(FEATURE_NAMES) + 1),
    ]
    for label, values in (("mean", norm.mean), ("std", norm.std)):
        lines.append(f"| {label} | " + " | ".join(f"{v:.4g}" for v in values) + " |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--markdown",
        action="store_true",
        help="print the 29 x 13 table and its z-score statistics as markdown",
    )
    args = parser.parse_args(argv)
    if args.markdown:
        print(markdown_table())
        print()
        print(normalisation_markdown())
    else:
        for r, values in zip(ROBOTS, feature_table(), strict=True):
            print(r.name, " ".join(f"{v:.6g}" for v in values))


if __name__ == "__main__":
    main()
