"""The humanoid task (``tasks/humanoid``): stand-and-reach on the floating base."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from producers.embodiment.policies.frozen_core import ACT_PAD, OBS_PAD
from producers.embodiment.sim.episodes import run_controller
from producers.embodiment.sim.rollout import ObservationPolicy
from producers.embodiment.tasks import floating
from producers.embodiment.tasks.humanoid import episodes, expert
from producers.embodiment.tasks.humanoid import task as hum
from producers.embodiment.tasks.humanoid.body import FOOT_BOXES
from producers.embodiment.tasks.humanoid.task import (
    HUMANOIDS,
    TASK_FRAME,
    HumanoidConfig,
    make_task,
    sample_goals,
)

pytestmark = [pytest.mark.mujoco, pytest.mark.usefixtures("menagerie")]


def _hold_home(task: hum.HumanoidTask) -> ObservationPolicy:
    return ObservationPolicy(
        lambda obs: np.broadcast_to(task.home_action, (len(obs), task.action_dim))
    )


def test_the_humanoids_are_the_eight_bipeds() -> None:
    assert HUMANOIDS == (
        "g1",
        "unitree_h1",
        "apptronik_apollo",
        "booster_t1",
        "robotis_op3",
        "toddlerbot_2xc",
        "toddlerbot_2xm",
        "fourier_n1",
    )
    with pytest.raises(ValueError, match="the humanoid task is for"):
        make_task("go2")


@pytest.mark.parametrize("robot", HUMANOIDS)
def test_the_task_builds_on_the_floor_with_gravity_and_runs_an_episode(robot: str) -> None:
    task = make_task(robot)
    m, b = task.model, task.body
    assert m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY
    assert not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert m.opt.gravity[2] == pytest.approx(-9.81)
    assert task.obs_dim == 2 * b.nu + 7 + TASK_FRAME <= OBS_PAD
    assert task.action_dim == b.nu <= ACT_PAD
    assert len(b.arm) >= 3 and b.reach > 0
    goals = sample_goals(task, np.random.default_rng(0), 1)
    rollout = run_controller(task, goals, _hold_home(task))
    assert rollout.observations.shape == (1, task.horizon, task.obs_dim)
    assert np.isfinite(rollout.observations).all()


@pytest.mark.parametrize("robot", sorted(FOOT_BOXES))
def test_the_stripped_feet_get_soles_that_touch_the_floor(robot: str) -> None:
    task = make_task(robot)
    m = task.model
    soles = {m.geom(f"gate_{name}_sole").id for name in FOOT_BOXES[robot]}
    data = mujoco.MjData(m)
    data.qpos[:] = task.body.home_qpos
    data.ctrl[:] = task.home_ctrl
    mujoco.mj_step(m, data, 100)
    touching = {int(c.geom1) for c in data.contact[: data.ncon]} | {
        int(c.geom2) for c in data.contact[: data.ncon]
    }
    assert soles <= touching
    # Holding the standing command, the body stands on them for the whole episode.
    rollout = run_controller(task, np.zeros((1, 3)), _hold_home(task))
    assert not rollout.fell.any()


def test_the_arm_commands_a_wide_window_and_the_stance_a_narrow_one() -> None:
    task = make_task("unitree_h1")
    b, c = task.body, task.config
    home = b.home_qpos[b.joint_qpos]
    stance = np.setdiff1d(np.arange(b.nu), b.arm)
    assert (
        b.high - b.low <= 2 * np.where(np.isin(np.arange(b.nu), b.arm), 1.0, 0.25) + 1e-12
    ).all()
    np.testing.assert_allclose(b.high[stance] - home[stance], c.stance_window)
    assert (b.high[b.arm] - b.low[b.arm] > 2 * c.stance_window).all()
    # the home action holds the standing pose exactly
    np.testing.assert_allclose(task.home_ctrl, home * b.ctrl_scale, atol=1e-12)


def test_success_needs_the_hand_on_the_goal_and_no_fall() -> None:
    task = make_task("g1")
    tol = task.config.tolerance * task.body.reach
    assert task.tolerance_m == pytest.approx(tol)
    decided = task.is_success(
        np.array([0.0, tol, tol * (1 + 1e-9), 0.0]), np.array([False, False, False, True])
    )
    np.testing.assert_array_equal(decided, [True, True, False, False])


def test_fallen_is_low_or_tilted() -> None:
    task = make_task("unitree_h1")
    c, h = task.config, task.body.standing_height
    qpos = np.tile(task.body.home_qpos, (4, 1))
    qpos[1, 2] = c.fall_height * h * (1 - 1e-6)  # too low
    tilt = np.radians(c.fall_tilt_deg) * 1.01
    qpos[2, 3:7] = [np.cos(tilt / 2), np.sin(tilt / 2), 0.0, 0.0]  # rolled past the bound
    tilt = np.radians(c.fall_tilt_deg) * 0.99
    qpos[3, 3:7] = [np.cos(tilt / 2), 0.0, np.sin(tilt / 2), 0.0]  # pitched inside it
    np.testing.assert_array_equal(task.fallen(qpos), [False, True, True, False])


def test_observation_ends_in_the_task_frame() -> None:
    task = make_task("booster_t1")
    b = task.body
    qpos = b.home_qpos[None].copy()
    qvel = np.zeros((1, task.model.nv))
    hand, goal = np.array([[0.2, 0.1, 0.6]]), np.array([[0.4, 0.2, 0.5]])
    obs = task.observe(qpos, qvel, hand, goal)
    assert obs.shape == (1, task.obs_dim)
    start, stop = task.task_frame
    assert stop - start == TASK_FRAME and stop == task.obs_dim
    rot = np.eye(3)  # the home base is upright and faces +x
    np.testing.assert_allclose(b.home_qpos[3:7], [1, 0, 0, 0], atol=1e-9)
    base = b.home_qpos[:3]
    frame = np.concatenate([(goal - hand) @ rot, (hand - base) @ rot, (goal - base) @ rot], -1)
    np.testing.assert_allclose(obs[:, start:stop], frame / b.reach, atol=1e-12)
    # the balance block: gravity straight down in the base frame, no spin, standing height
    np.testing.assert_allclose(obs[0, 2 * b.nu : 2 * b.nu + 7], [0, 0, -1, 0, 0, 0, 0], atol=1e-12)


def test_goals_lie_ahead_and_away_from_the_home_hand() -> None:
    task = make_task("fourier_n1")
    goals = sample_goals(task, np.random.default_rng(3), 20)
    b = task.body
    assert (goals[:, 0] > b.home_qpos[0]).all()
    data = mujoco.MjData(task.model)
    data.qpos[:] = b.home_qpos
    mujoco.mj_kinematics(task.model, data)
    home_hand = data.site_xpos[b.effector_site]
    gap = np.linalg.norm(goals - home_hand, axis=1)
    assert (gap >= task.config.min_goal_distance * task.tolerance_m).all()
    np.testing.assert_array_equal(goals, sample_goals(task, np.random.default_rng(3), 20))


def test_expert_solves_the_task_on_one_body() -> None:
    stats = episodes.run_expert_episodes("g1", 6, seed=0)
    assert stats.success_rate >= 0.8, stats
    assert stats.fall_rate == 0.0


def test_without_its_balance_feedback_the_expert_falls() -> None:
    # Balance matters: booster_t1's own servos (75 N m / rad) cannot hold it upright
    # alone; it topples within about 2.5 s, so the episodes here run 4 s.
    long = HumanoidConfig(horizon=80)
    calm = expert.ExpertConfig(k_tilt=0.0, k_rate=0.0)
    stats = episodes.run_expert_episodes("booster_t1", 4, seed=0, config=long, expert_config=calm)
    assert stats.fall_rate >= 0.5, stats
    assert episodes.run_expert_episodes("booster_t1", 4, seed=0, config=long).fall_rate == 0.0


def test_holding_the_stance_fails_every_goal() -> None:
    task = make_task("g1")
    stats = episodes.evaluate_policy(
        "g1", lambda obs: np.broadcast_to(task.home_action, (len(obs), task.action_dim)), 6, 0
    )
    assert stats.success_rate == 0.0 and stats.fall_rate == 0.0


def test_expert_runs_are_deterministic_given_a_seed() -> None:
    a = episodes.demonstrations("robotis_op3", 3, seed=5)
    b = episodes.demonstrations("robotis_op3", 3, seed=5)
    for field in ("observations", "actions", "goals", "success", "final_distance"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert not np.array_equal(a.goals, episodes.demonstrations("robotis_op3", 3, seed=6).goals)
    assert np.abs(a.actions).max() <= 1.0


@pytest.mark.slow
@pytest.mark.parametrize("robot", HUMANOIDS)
def test_expert_solves_the_task(robot: str) -> None:
    stats = episodes.run_expert_episodes(robot, 50, seed=0)
    assert stats.n_episodes == 50
    assert stats.success_rate >= 0.8, f"{robot}: {stats}"


def test_the_module_functions_run_under_jax_numpy() -> None:
    jnp = pytest.importorskip("jax.numpy")
    task = make_task("toddlerbot_2xc")
    rng = np.random.default_rng(0)
    qpos = np.tile(task.body.home_qpos, (2, 1))
    qpos[:, 3:7] = [[0.99, 0.1, 0.05, 0.0], [0.98, -0.05, 0.2, 0.01]]
    qpos[:, 3:7] /= np.linalg.norm(qpos[:, 3:7], axis=1, keepdims=True)
    qvel = rng.normal(size=(2, task.model.nv))
    hand, goal = rng.normal(size=(2, 3)), sample_goals(task, rng, 2)
    want = task.observe(qpos, qvel, hand, goal)
    got = task.observe(
        jnp.asarray(qpos), jnp.asarray(qvel), jnp.asarray(hand), jnp.asarray(goal), jnp
    )
    np.testing.assert_allclose(np.asarray(got), want, atol=1e-5)
    assert bool(jnp.all(floating.fallen(task, jnp.asarray(qpos), jnp) == task.fallen(qpos)))
    action = rng.uniform(-1.2, 1.2, size=(2, task.action_dim))
    np.testing.assert_allclose(
        np.asarray(task.action_to_ctrl(jnp.asarray(action), jnp)),
        task.action_to_ctrl(action),
        atol=1e-5,
    )
    e = expert.plan(task, goal)
    np.testing.assert_allclose(
        np.asarray(expert.expert_action(e, jnp.asarray(qpos), jnp.asarray(qvel), jnp)),
        expert.expert_action(e, qpos, qvel),
        atol=1e-5,
    )


def test_config_validation() -> None:
    with pytest.raises(ValueError, match="tolerance: must be positive"):
        HumanoidConfig(tolerance=0.0)
    with pytest.raises(ValueError, match="fall_height: must be in"):
        HumanoidConfig(fall_height=1.0)
    with pytest.raises(ValueError, match="horizon: must be at least 1"):
        HumanoidConfig(horizon=0)


@pytest.mark.slow
def test_mjx_runs_the_same_episodes() -> None:
    # One definition for both backends: the expert's episodes agree under MJX (about 2 min
    # on a CPU, mostly compilation).
    pytest.importorskip("mujoco.mjx")
    cpu = episodes.demonstrations("robotis_op3", 2, seed=0)
    mjx = episodes.demonstrations("robotis_op3", 2, seed=0, backend="mjx")
    np.testing.assert_array_equal(cpu.success, mjx.success)
    np.testing.assert_allclose(mjx.final_distance, cpu.final_distance, atol=1e-3)
    np.testing.assert_allclose(mjx.actions, cpu.actions, atol=0.05)
