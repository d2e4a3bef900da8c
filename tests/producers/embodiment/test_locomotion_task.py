"""The locomotion task: constants, validation, observation and action, falls, the PD layer."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from producers.embodiment.sim import backend_mujoco
from producers.embodiment.sim.robots import ROBOT_NAMES, get_robot
from producers.embodiment.sim.rollout import ObservationPolicy
from producers.embodiment.tasks import floating
from producers.embodiment.tasks.floating import action_to_ctrl, joints_to_action
from producers.embodiment.tasks.locomotion import task as loco
from producers.embodiment.tasks.locomotion.body import FOOT_RADIUS, PD_KP
from producers.embodiment.tasks.locomotion.task import (
    QUADRUPEDS,
    TASK_VERSION,
    LocomotionConfig,
    make_task,
    sample_goals,
    skip_pairs,
)

pytestmark = [pytest.mark.mujoco, pytest.mark.usefixtures("menagerie")]


def test_constants() -> None:
    assert TASK_VERSION == "locomotion.v2"
    assert QUADRUPEDS == (
        "go2",
        "unitree_a1",
        "unitree_go1",
        "anymal_c",
        "anymal_b",
        "spot",
        "google_barkour_vb",
    )
    # Every quadruped of the registry (issue 22: the class task covers all seven).
    assert set(QUADRUPEDS) == {r for r in ROBOT_NAMES if get_robot(r).robot_class == "quadruped"}
    c = LocomotionConfig()
    assert (c.control_hz, c.horizon, c.target_distance, c.tolerance) == (50.0, 400, 1.0, 0.4)
    assert loco.DEMO_NOISE == 0.0
    # The success radius is the tolerance in the body's standing heights (v2).
    assert make_task("go2").success_radius == pytest.approx(0.4 * 0.27)
    assert make_task("spot").success_radius == pytest.approx(0.4 * 0.46)
    assert (c.fall_height, c.fall_tilt_deg) == (0.5, 60.0)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("control_hz", 0.0, "control_hz: must be positive"),
        ("horizon", 0, "horizon: must be at least 1"),
        ("target_distance", -1.0, "target_distance: must be positive"),
        ("tolerance", 0.0, "tolerance: must be positive"),
        ("fall_height", 1.0, r"fall_height: must be in \[0, 1\)"),
        ("fall_tilt_deg", 0.0, r"fall_tilt_deg: must be in \(0, 180\]"),
        ("action_window", 0.0, "action_window: must be positive"),
        ("clock_hz", -1.0, "clock_hz: must be non-negative"),
    ],
)
def test_config_validation(field: str, value: float, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        LocomotionConfig(**{field: value})


def test_only_the_quadrupeds() -> None:
    with pytest.raises(ValueError, match="robot: 'unitree_h1' is not one of the locomotion bodies"):
        make_task("unitree_h1")
    with pytest.raises(ValueError, match="not a whole number"):
        make_task("go2", LocomotionConfig(control_hz=30.0))


@pytest.mark.parametrize("robot", QUADRUPEDS)
def test_model_and_shapes(robot: str) -> None:
    task = make_task(robot)
    m = task.model
    assert make_task(robot) is task  # cached
    assert (m.nq, m.nv, m.nu) == (19, 18, 12)
    # barkour's scene steps at 1 ms, every other body's at 2 ms: 50 Hz control for all.
    assert task.n_substeps == (20 if robot == "google_barkour_vb" else 10)
    assert task.control_dt == pytest.approx(0.02)
    assert not m.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    assert m.opt.gravity[2] < 0
    assert task.obs_dim == 38 and task.action_dim == 12
    b = task.body
    assert sorted(b.legs.reshape(-1).tolist()) == list(range(12))
    assert ((b.high - b.low) > 0).all() and ((b.high - b.low) <= 2.0 + 1e-12).all()


@pytest.mark.parametrize("robot", QUADRUPEDS)
def test_observation_at_home(robot: str) -> None:
    task = make_task(robot)
    b = task.body
    qpos = np.tile(b.home_qpos, (2, 1))
    qvel = np.zeros((2, task.model.nv))
    goal = np.array([[b.home_qpos[0] + 1.0, b.home_qpos[1], 0.0]] * 2)
    obs = task.observe(qpos, qvel, qpos[:, :3], goal)
    assert obs.shape == (2, 38)
    np.testing.assert_allclose(obs[:, :12], task.home_action[None].repeat(2, 0), atol=1e-12)
    np.testing.assert_allclose(obs[:, 12:24], 0.0)
    np.testing.assert_allclose(obs[:, 24:27], [[0.0, 0.0, -1.0]] * 2, atol=1e-12)
    np.testing.assert_allclose(obs[:, 27:33], 0.0)
    # The target along world +x, seen from the base: the ANYmals' bases face -x.
    facing = -1.0 if robot in ("anymal_c", "anymal_b") else 1.0
    expected = [
        facing / task.config.target_distance,
        0.0,
        -b.standing_height / task.config.target_distance,
    ]
    np.testing.assert_allclose(obs[:, 33:36], [expected] * 2, atol=1e-12)
    np.testing.assert_allclose(obs[:, 36:], [[0.0, 1.0]] * 2, atol=1e-12)
    later = task.observe(qpos, qvel, qpos[:, :3], goal, t=7)
    phase = 2 * np.pi * task.config.clock_hz * task.control_dt * 7
    np.testing.assert_allclose(later[:, 36:], [[np.sin(phase), np.cos(phase)]] * 2, atol=1e-12)


def test_base_velocity_and_gravity_in_the_base_frame() -> None:
    task = make_task("go2")
    qpos = task.body.home_qpos[None].copy()
    yaw = np.pi / 2  # base turned to face world +y
    qpos[0, 3:7] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
    qvel = np.zeros((1, 18))
    qvel[0, 1] = 0.54  # world +y: straight ahead
    qvel[0, 5] = 2.0  # yaw rate, already in the base frame
    obs = task.observe(qpos, qvel, qpos[:, :3], np.zeros((1, 3)))
    np.testing.assert_allclose(obs[0, 27:30], [0.54 / 0.27, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(obs[0, 30:33], [0.0, 0.0, 2.0 * 0.02], atol=1e-12)
    np.testing.assert_allclose(obs[0, 24:27], [0.0, 0.0, -1.0], atol=1e-12)


@pytest.mark.parametrize("robot", QUADRUPEDS)
def test_action_is_a_joint_target_over_the_range(robot: str) -> None:
    task = make_task(robot)
    b = task.body
    q = b.low + np.array([0.0, 0.25, 1.0] * 4) * (b.high - b.low)
    action = joints_to_action(task, q[None])
    np.testing.assert_allclose(action[0], np.array([-1.0, -0.5, 1.0] * 4), atol=1e-12)
    np.testing.assert_allclose(action_to_ctrl(task, action)[0], q * b.ctrl_scale, atol=1e-12)
    np.testing.assert_allclose(
        action_to_ctrl(task, np.full((1, 12), 7.0))[0], b.high * b.ctrl_scale
    )
    np.testing.assert_allclose(task.home_ctrl, b.home_qpos[b.joint_qpos] * b.ctrl_scale, atol=1e-12)


@pytest.mark.parametrize("robot", QUADRUPEDS)
def test_skip_pairs_name_each_actuators_own_joint(robot: str) -> None:
    task = make_task(robot)
    pairs = skip_pairs(task)
    assert [a for _, a in pairs] == list(range(12))
    home = task.body.home_qpos
    base = task.observe(home[None], np.zeros((1, 18)), home[None, :3], np.zeros((1, 3)))
    for column, actuator in pairs:
        qpos = home.copy()
        joint = task.model.actuator_trnid[actuator, 0]
        qpos[task.model.jnt_qposadr[joint]] += 0.01
        obs = task.observe(qpos[None], np.zeros((1, 18)), qpos[None, :3], np.zeros((1, 3)))
        moved = np.flatnonzero(np.abs(obs - base)[0, :12] > 1e-12)
        assert moved.tolist() == [column]


def test_goals_on_the_floor_at_the_stated_distance() -> None:
    task = make_task("unitree_go1")
    goals = sample_goals(task, np.random.default_rng(3), 200)
    assert goals.shape == (200, 3)
    np.testing.assert_allclose(goals[:, 2], 0.0)
    np.testing.assert_allclose(np.hypot(goals[:, 0], goals[:, 1]), 1.0, atol=1e-12)
    angles = np.arctan2(goals[:, 1], goals[:, 0])
    assert (np.histogram(angles, bins=4, range=(-np.pi, np.pi))[0] > 30).all()
    np.testing.assert_array_equal(goals, sample_goals(task, np.random.default_rng(3), 200))
    with pytest.raises(ValueError, match="n: must be non-negative"):
        sample_goals(task, np.random.default_rng(0), -1)


def test_falls_distance_and_success() -> None:
    task = make_task("unitree_a1")
    h = task.body.standing_height
    qpos = np.tile(task.body.home_qpos, (4, 1))
    qpos[1, 2] = 0.49 * h
    for i, deg in ((2, 59.0), (3, 61.0)):
        qpos[i, 3:7] = [np.cos(np.radians(deg) / 2), np.sin(np.radians(deg) / 2), 0.0, 0.0]
    assert task.fallen(qpos).tolist() == [False, True, False, True]
    assert task.fallen(qpos[None]).shape == (1, 4)
    dist = task.distance(np.array([[0.3, 0.4, 0.27]]), np.array([[0.0, 0.0, 0.0]]))
    np.testing.assert_allclose(dist, [0.5])
    r = 0.4 * h  # the success radius: tolerance 0.4 standing heights
    success = task.is_success(np.array([r, r + 1e-9, 0.1]), np.array([False, False, True]))
    assert success.tolist() == [True, False, False]


def test_pd_layer_holds_go2_standing() -> None:
    task = make_task("go2")
    m = task.model
    # go2's torque motors are position servos now, clipped to the motors' own torques.
    np.testing.assert_allclose(m.actuator_gainprm[:, 0], PD_KP)
    np.testing.assert_allclose(m.actuator_biasprm[:, 1], -PD_KP)
    assert m.actuator_forcelimited.all()
    np.testing.assert_allclose(np.abs(m.actuator_forcerange).max(axis=1), [23.7, 23.7, 45.43] * 4)
    hold = task.home_action
    goals = sample_goals(task, np.random.default_rng(0), 2)
    policy = ObservationPolicy(lambda obs: np.broadcast_to(hold, (len(obs), 12)))
    rollout = backend_mujoco.run(task, goals, policy, horizon=150)  # 3 s
    heights = rollout.qpos[:, :, 2]
    assert (heights > 0.9 * task.body.standing_height).all(), heights.min()
    assert not rollout.fell.any()
    np.testing.assert_allclose(rollout.qpos[:, -1, :2], 0.0, atol=0.02)


def test_barkour_stands_on_the_added_foot_spheres() -> None:
    # The mesh-stripped barkour has no collision geometry of its own (PROVENANCE.md):
    # the task adds a sphere at each foot site, and the body stands on them.
    task = make_task("google_barkour_vb")
    m = task.model
    robot_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0]
    assert [m.geom(g).name for g in robot_geoms] == [
        "gate_foot_front_left",
        "gate_foot_hind_left",
        "gate_foot_front_right",
        "gate_foot_hind_right",
    ]
    np.testing.assert_allclose(m.geom_size[robot_geoms, 0], FOOT_RADIUS)
    assert (m.geom_type[robot_geoms] == mujoco.mjtGeom.mjGEOM_SPHERE).all()
    # Every other body keeps exactly its own upstream geoms.
    assert make_task("spot").model.ngeom == 5 and make_task("go2").model.ngeom > 5
    hold = task.home_action
    goals = sample_goals(task, np.random.default_rng(0), 2)
    policy = ObservationPolicy(lambda obs: np.broadcast_to(hold, (len(obs), 12)))
    rollout = backend_mujoco.run(task, goals, policy, horizon=100)  # 2 s
    assert (rollout.qpos[:, :, 2] > 0.85 * task.body.standing_height).all()
    assert not rollout.fell.any()


def test_the_module_functions_run_under_jax_numpy() -> None:
    jnp = pytest.importorskip("jax.numpy")
    task = make_task("go2")
    qpos = np.tile(task.body.home_qpos, (2, 1))
    goal = sample_goals(task, np.random.default_rng(0), 2)
    want = task.observe(qpos, np.zeros((2, 18)), qpos[:, :3], goal, t=7)
    got = task.observe(
        jnp.asarray(qpos), jnp.zeros((2, 18)), jnp.asarray(qpos[:, :3]), jnp.asarray(goal), jnp, t=7
    )
    np.testing.assert_allclose(np.asarray(got), want, atol=1e-5)
    assert bool(jnp.all(floating.fallen(task, jnp.asarray(qpos), jnp) == task.fallen(qpos)))
