from __future__ import annotations

import numpy as np
import pytest

from producers.embodiment.sim.robots import ROBOT_NAMES
from producers.embodiment.sim.task_model import effector_positions
from producers.embodiment.tasks.reach.episodes import (
    demonstrations,
    evaluate_policy,
    run_expert_episodes,
)
from producers.embodiment.tasks.reach.expert import ExpertConfig, solve_ik
from producers.embodiment.tasks.reach.task import make_task, sample_goals

pytestmark = [pytest.mark.mujoco, pytest.mark.usefixtures("menagerie")]


@pytest.mark.parametrize("robot", ROBOT_NAMES)
def test_expert_solves_the_task(robot: str) -> None:
    stats = run_expert_episodes(robot, 50, seed=0)
    assert stats.n_episodes == 50
    assert stats.env_steps == 50 * make_task(robot).config.horizon
    assert stats.success_rate >= 0.9, f"{robot}: {stats}"


def test_ik_reaches_its_goals() -> None:
    task = make_task("kinova_gen3")
    goals = sample_goals(task, np.random.default_rng(3), 10)
    solution = solve_ik(task, goals)
    assert solution.converged.all()
    b = task.body
    joints = b.actuator_joint[b.chain]
    qpos = b.home_qpos + (solution.q - b.home_qpos[joints]) @ b.coupling[:, b.chain].T
    reached = effector_positions(b, qpos)
    np.testing.assert_allclose(
        np.linalg.norm(reached - goals, axis=1), solution.residual, atol=1e-12
    )
    assert (solution.residual < 0.1 * task.tolerance_m).all()


def test_demonstrations_are_deterministic() -> None:
    a = demonstrations("unitree_go1", 4, seed=11)
    b = demonstrations("unitree_go1", 4, seed=11)
    for field in ("observations", "actions", "goals", "success", "final_distance"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    c = demonstrations("unitree_go1", 4, seed=12)
    assert not np.array_equal(a.goals, c.goals)
    task = make_task("unitree_go1")
    assert a.observations.shape == (4, task.config.horizon, task.obs_dim)
    assert a.actions.shape == (4, task.config.horizon, task.action_dim)
    assert np.abs(a.actions).max() <= 1.0


def test_holding_home_fails_every_goal() -> None:
    task = make_task("ur5e")
    stats = evaluate_policy(
        "ur5e",
        lambda obs: np.broadcast_to(task.body.home_action, (len(obs), task.action_dim)),
        8,
        seed=0,
    )
    assert stats.success_rate == 0.0
    assert stats.mean_final_distance >= task.config.min_goal_distance * task.tolerance_m


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_episodes": 0}, "n_episodes: must be at least 1"),
        ({"seed": -1}, "seed: must be a non-negative integer"),
        ({"backend": "warp"}, "backend: must be one of"),
    ],
)
def test_entry_point_validation(kwargs: dict, message: str) -> None:
    args = {"robot_name": "ur5e", "n_episodes": 2, "seed": 0} | kwargs
    with pytest.raises(ValueError, match=message):
        run_expert_episodes(**args)


def test_expert_config_validation() -> None:
    with pytest.raises(ValueError, match="max_step: must be positive"):
        ExpertConfig(max_step=0.0)
    with pytest.raises(ValueError, match="ik_restarts: must be non-negative"):
        ExpertConfig(ik_restarts=-1)
