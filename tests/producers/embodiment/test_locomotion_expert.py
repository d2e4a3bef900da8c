"""The locomotion expert (a steered trot) and the episode functions built on it."""

from __future__ import annotations

import numpy as np
import pytest

from producers.embodiment.sim import backend_mujoco
from producers.embodiment.tasks.locomotion import episodes
from producers.embodiment.tasks.locomotion.expert import GaitParams, load_gaits, plan
from producers.embodiment.tasks.locomotion.task import QUADRUPEDS, make_task, sample_goals

pytestmark = [pytest.mark.mujoco, pytest.mark.usefixtures("menagerie")]

BAR = 0.8  # the bar on the CPU backend
# Bodies whose expert is known to fall short of BAR, with the level it does reach
# (docs/tasks.md, "Quadrupeds (7)": barkour 0.62 over 50 episodes, seed 0); the tests
# hold it there so a regression still shows.
BELOW_BAR = {"google_barkour_vb": 0.6}


class _Noisy:
    """The expert with DART's Gaussian action noise (std ``sigma``) on every actuator."""

    def __init__(self, expert, sigma: float, seed: int) -> None:
        self.expert, self.sigma, self.rng = expert, sigma, np.random.default_rng(seed)

    def __call__(self, obs, state, xp):
        action = np.asarray(self.expert(obs, state, xp))
        return np.clip(action + self.sigma * self.rng.standard_normal(action.shape), -1.0, 1.0)


def test_every_body_has_a_searched_gait() -> None:
    gaits = load_gaits()
    assert sorted(gaits) == sorted(QUADRUPEDS)
    for robot in QUADRUPEDS:
        assert plan(make_task(robot), np.zeros((1, 3))).params == gaits[robot]


def test_validation() -> None:
    with pytest.raises(ValueError, match="v_max: must be positive"):
        GaitParams(v_max=0.0)
    with pytest.raises(ValueError, match="lift: must be finite"):
        GaitParams(lift=float("nan"))
    with pytest.raises(ValueError, match=r"goals: expected shape \(B, 3\)"):
        plan(make_task("go2"), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="robot: 'ur5e' is not one of the locomotion bodies"):
        episodes.run_expert_episodes("ur5e", 2, 0)
    with pytest.raises(ValueError, match="n_episodes: must be at least 1"):
        episodes.run_expert_episodes("go2", 0, 0)


def test_deterministic() -> None:
    task = make_task("unitree_go1")
    goals = sample_goals(task, np.random.default_rng(5), 2)
    first = backend_mujoco.run(task, goals, plan(task, goals), horizon=60)
    again = backend_mujoco.run(task, goals, plan(task, goals), horizon=60)
    np.testing.assert_array_equal(first.qpos, again.qpos)
    np.testing.assert_array_equal(first.actions, again.actions)
    a = episodes.demonstrations("unitree_go1", 2, 4)
    b = episodes.demonstrations("unitree_go1", 2, 4)
    np.testing.assert_array_equal(a.observations, b.observations)
    assert a.observations.shape == (2, 400, 38) and a.actions.shape == (2, 400, 12)
    assert np.abs(a.actions).max() <= 1.0


@pytest.mark.parametrize("robot", QUADRUPEDS)
def test_expert_reaches_targets(robot: str) -> None:
    # The first 8 of seed 0's 50 evaluation targets; the full 50 are the slow test below.
    stats = episodes.run_expert_episodes(robot, 8, 0)
    assert stats.success_rate >= (0.5 if robot in BELOW_BAR else 0.75), stats
    task = make_task(robot)
    assert stats.env_steps == 8 * task.horizon
    assert stats.physics_steps == 8 * task.horizon * task.n_substeps


@pytest.mark.parametrize("robot", QUADRUPEDS)
def test_expert_is_closed_loop_under_dart_noise(robot: str) -> None:
    # The producer records the clean expert at states its noisy actions lead to: the
    # expert must keep the body up and keep heading for the target.
    task = make_task(robot)
    goals = sample_goals(task, np.random.default_rng(7), 8)
    rollout = backend_mujoco.run(task, goals, _Noisy(plan(task, goals), 0.1, 7))
    assert rollout.fell.mean() <= 0.25, rollout.fell
    assert np.median(rollout.final_distance) < 0.6, rollout.final_distance


def test_standing_still_never_succeeds() -> None:
    task = make_task("go2")
    hold = task.home_action
    stats = episodes.evaluate_policy("go2", lambda obs: np.broadcast_to(hold, (len(obs), 12)), 4, 0)
    assert stats.success_rate == 0.0 and stats.fall_rate == 0.0
    assert stats.mean_final_distance == pytest.approx(1.0, abs=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("robot", QUADRUPEDS)
def test_expert_meets_the_bar_over_50_episodes(robot: str) -> None:
    stats = episodes.run_expert_episodes(robot, 50, 0)
    assert stats.success_rate >= BELOW_BAR.get(robot, BAR), stats


def test_the_task_fixes_its_own_demonstration_noise() -> None:
    # locomotion.v2 demonstrations are the clean expert whatever the budget's demo_noise
    # (docs/tasks.md, "Quadrupeds (7)"); every other task keeps the budget's.
    from producers.embodiment.policies import transfer
    from producers.embodiment.tasks.family import family
    from producers.embodiment.tasks.locomotion import task as loco

    assert loco.DEMO_NOISE == 0.0 and family("locomotion").demo_noise == 0.0
    assert family("reach").demo_noise is None and family("arm").demo_noise is None
    shaken = transfer.demonstrations("go2", 0, 1, "adapt", 0.1, "locomotion")
    clean = transfer.demonstrations("go2", 0, 1, "adapt", 0.0, "locomotion")
    np.testing.assert_array_equal(np.asarray(shaken.obs), np.asarray(clean.obs))
