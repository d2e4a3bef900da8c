"""The arm task (``tasks/arm``): gravity on, the success rule, the task frame, the expert."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from producers.embodiment.sim.episodes import run_controller
from producers.embodiment.sim.rollout import ObservationPolicy
from producers.embodiment.tasks.arm import episodes, expert
from producers.embodiment.tasks.arm.task import ARMS, TASK_FRAME, ArmConfig, make_task
from producers.embodiment.tasks.reach.task import make_task as make_reach
from producers.embodiment.tasks.reach.task import sample_goals

pytestmark = [pytest.mark.mujoco, pytest.mark.usefixtures("menagerie")]


def test_the_arms_are_the_fourteen_fixed_base_bodies() -> None:
    assert len(ARMS) == 14
    assert {"ur5e", "ur10e", "panda", "stanford_tidybot"} <= set(ARMS)
    with pytest.raises(ValueError, match="the arm task is for the fixed-base arms"):
        make_task("go2")


def test_gravity_is_on_and_no_link_is_compensated() -> None:
    for robot in ("agilex_piper", "ur5e"):
        model = make_task(robot).model
        assert not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY
        assert model.opt.gravity[2] == pytest.approx(-9.81)
        assert np.all(model.body_gravcomp == 0.0)
    # the old reach task keeps gravity off
    assert make_reach("ur5e").model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY


def test_success_rule_is_the_tolerance_of_the_reach() -> None:
    task = make_task("ur5e")
    tol = task.config.tolerance * task.body.reach
    assert task.tolerance_m == pytest.approx(tol)
    decided = task.is_success(np.array([0.0, tol, tol * (1 + 1e-9), 1.0]), np.zeros(4, bool))
    np.testing.assert_array_equal(decided, [True, True, False, False])


def test_observation_ends_in_the_task_frame() -> None:
    task = make_task("panda")
    b = task.body
    goals = np.array([[0.3, 0.2, 0.5]])
    qpos, qvel = b.home_qpos[None], np.zeros((1, b.n))
    effector = np.array([[0.1, 0.0, 0.6]])
    obs = task.observe(qpos, qvel, effector, goals)
    assert obs.shape == (1, 2 * b.n + TASK_FRAME) == (1, task.obs_dim)
    start, stop = task.task_frame
    assert (start, stop) == (2 * b.n, task.obs_dim)
    rot, reach = b.base_rot, b.reach
    frame = np.concatenate(
        [(goals - effector) @ rot, (effector - b.base_pos) @ rot, (goals - b.base_pos) @ rot],
        axis=-1,
    )
    np.testing.assert_allclose(obs[:, start:stop], frame / reach)


def test_the_servos_sag_without_the_gravity_lead() -> None:
    # Holding the home command, the arm sags under gravity: its own servos carry the load.
    task = make_task("ur10e")
    hold = ObservationPolicy(
        lambda obs: np.broadcast_to(task.body.home_action, (len(obs), task.action_dim))
    )
    rollout = run_controller(task, np.zeros((1, 3)), hold)
    moved = np.abs(rollout.qpos[0, -1] - task.body.home_qpos).max()
    assert moved > 1e-3


def test_gravity_lead_is_load_over_stiffness() -> None:
    task = make_task("ur5e")
    goals = sample_goals(task, np.random.default_rng(1), 3)
    q = expert.solve_ik(task, goals).q
    lead = expert.gravity_lead(task, q)
    assert lead.shape == q.shape
    assert np.abs(lead).max() > 1e-3  # the shoulder carries the arm
    # The planned configuration is held at rest under the command q + lead.
    b, m = task.body, task.model
    data = mujoco.MjData(m)
    data.qpos[:] = expert.chain_qpos(task, q[0])
    mujoco.mj_forward(m, data)
    dofs = b.actuator_joint[b.chain]
    held = b.stiffness[b.chain] * lead[0]
    np.testing.assert_allclose(held, data.qfrc_bias[dofs] - data.qfrc_passive[dofs], atol=1e-9)


def test_expert_solves_the_task_on_a_control_arm() -> None:
    stats = episodes.run_expert_episodes("ur10e", 50, seed=0)
    assert stats.n_episodes == 50
    assert stats.success_rate >= 0.8, stats


@pytest.mark.slow
@pytest.mark.parametrize("robot", ARMS)
def test_expert_solves_the_task(robot: str) -> None:
    stats = episodes.run_expert_episodes(robot, 50, seed=0)
    assert stats.n_episodes == 50
    assert stats.success_rate >= 0.8, f"{robot}: {stats}"


def test_expert_runs_are_deterministic_given_a_seed() -> None:
    a = episodes.demonstrations("panda", 4, seed=5)
    b = episodes.demonstrations("panda", 4, seed=5)
    for field in ("observations", "actions", "goals", "success", "final_distance"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    c = episodes.demonstrations("panda", 4, seed=6)
    assert not np.array_equal(a.goals, c.goals)
    assert np.abs(a.actions).max() <= 1.0


def test_holding_home_fails_every_goal() -> None:
    task = make_task("panda")
    stats = episodes.evaluate_policy(
        "panda",
        lambda obs: np.broadcast_to(task.body.home_action, (len(obs), task.action_dim)),
        8,
        seed=0,
    )
    assert stats.success_rate == 0.0


def test_config_validation() -> None:
    with pytest.raises(ValueError, match="tolerance: must be positive"):
        ArmConfig(tolerance=0.0)
