"""MuJoCo C and MJX run the same task definition to the same trajectories.

Tolerance: 1e-4 (rad, m, or normalised units) on every qpos and observation
of a 10-control-step rollout, batch 2, for an arm, a quadruped and a humanoid.
MJX computes in float32; the measured gap is about 1e-6. The actions stay
within 0.3 % of the normalised range around home, so no servo reaches its
force limit: with a saturated servo MJX's ``implicitfast`` still counts the
servo's velocity gain in the implicit derivative and MuJoCo C drops it, and
trajectories drift apart by up to ~0.1 rad (ur5e) although episode outcomes
agree; ``test_expert_outcomes_agree`` pins that down.
"""

from __future__ import annotations

import os

import mujoco
import numpy as np
import pytest

from producers.embodiment.sim import backend_mujoco
from producers.embodiment.sim.backend_mjx import MjxRunner
from producers.embodiment.sim.rollout import Replay
from producers.embodiment.tasks.reach.expert import plan
from producers.embodiment.tasks.reach.task import ReachTask, action_to_ctrl, make_task, sample_goals

if not os.environ.get("MENAGERIE_ROOT"):
    pytest.importorskip("jax")  # with the variable set (CI) a missing JAX fails instead

pytestmark = [pytest.mark.mujoco, pytest.mark.slow, pytest.mark.usefixtures("menagerie")]

TOLERANCE = 1e-4
STEPS = 10
AMPLITUDE = 0.003


def _small_actions(task: ReachTask, rng: np.random.Generator) -> np.ndarray:
    noise = AMPLITUDE * rng.uniform(-1.0, 1.0, size=(2, STEPS, task.action_dim))
    return np.clip(task.body.home_action + noise, -1.0, 1.0)


def _peak_force_fraction(task: ReachTask, actions: np.ndarray) -> float:
    """Largest |actuator force| / force limit over every physics step (MuJoCo C)."""
    m = task.model
    limit = np.where(m.actuator_forcelimited, np.abs(m.actuator_forcerange).max(axis=1), np.inf)
    peak = 0.0
    for episode in actions:
        d = mujoco.MjData(m)
        d.qpos[:] = task.body.home_qpos
        for action in episode:
            d.ctrl[:] = action_to_ctrl(task, action[None])[0]
            for _ in range(task.n_substeps):
                mujoco.mj_step(m, d)
                peak = max(peak, float((np.abs(d.actuator_force) / limit).max()))
    return peak


@pytest.mark.parametrize("robot", ["ur5e", "go2", "unitree_h1"])
def test_same_trajectory(robot: str) -> None:
    task = make_task(robot)
    rng = np.random.default_rng(1)
    goals = sample_goals(task, rng, 2)
    actions = _small_actions(task, rng)
    assert _peak_force_fraction(task, actions) < 1.0
    reference = backend_mujoco.run(task, goals, Replay(actions), horizon=STEPS)
    mjx = MjxRunner(task).run(goals, Replay(actions), horizon=STEPS)
    np.testing.assert_allclose(mjx.qpos, reference.qpos, atol=TOLERANCE, rtol=0)
    np.testing.assert_allclose(mjx.observations, reference.observations, atol=TOLERANCE, rtol=0)
    np.testing.assert_allclose(mjx.distances, reference.distances, atol=TOLERANCE, rtol=0)
    np.testing.assert_array_equal(mjx.actions, reference.actions.astype(np.float32))


def test_expert_outcomes_agree() -> None:
    # The expert saturates servos, where the backends differ (module docstring).
    task = make_task("go2")
    goals = sample_goals(task, np.random.default_rng(0), 2)
    expert = plan(task, goals)
    reference = backend_mujoco.run(task, goals, expert)
    mjx = MjxRunner(task).run(goals, expert)
    np.testing.assert_allclose(mjx.qpos, reference.qpos, atol=1e-2, rtol=0)
    np.testing.assert_array_equal(mjx.success, reference.success)
    np.testing.assert_allclose(
        mjx.final_distance, reference.final_distance, atol=0.05 * task.tolerance_m
    )
