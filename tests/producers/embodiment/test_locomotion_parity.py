"""MuJoCo C and MJX run the locomotion task to the same short trajectory, contacts on.

unitree_a1 under its trot expert, batch 2, ``STEPS`` = 10 control steps (0.2 s: the
feet are on the floor, the first steps of the stance ramp and gait), MJX in float64
(``jax_enable_x64``) so that the gap measures the two solvers, not float32. Contacts
make long rollouts diverge (a contact that opens one substep apart changes the
trajectory), so the parity is tested over this short horizon only. Tolerance
``TOLERANCE`` on every qpos, observation and distance; docs/locomotion.md records the
gap seen.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from producers.embodiment.sim import backend_mujoco
from producers.embodiment.tasks.locomotion.expert import plan
from producers.embodiment.tasks.locomotion.task import make_task, sample_goals

if not os.environ.get("MENAGERIE_ROOT"):
    pytest.importorskip("jax")  # with the variable set (CI) a missing JAX fails instead

pytestmark = [pytest.mark.mujoco, pytest.mark.slow, pytest.mark.usefixtures("menagerie")]

TOLERANCE = 1e-3
STEPS = 10


def test_same_short_trajectory_with_contacts() -> None:
    import jax

    from producers.embodiment.sim.backend_mjx import MjxRunner

    task = make_task("unitree_a1")
    goals = sample_goals(task, np.random.default_rng(0), 2)
    expert = plan(task, goals)
    reference = backend_mujoco.run(task, goals, expert, horizon=STEPS)
    previous = jax.config.jax_enable_x64
    jax.config.update("jax_enable_x64", True)
    try:
        mjx = MjxRunner(task).run(goals, expert, horizon=STEPS)
    finally:
        jax.config.update("jax_enable_x64", previous)
    gap = np.abs(mjx.qpos - reference.qpos).max()
    print(f"max |qpos MJX - MuJoCo C| over {STEPS} control steps: {gap:.2e}")
    np.testing.assert_allclose(mjx.qpos, reference.qpos, atol=TOLERANCE, rtol=0)
    np.testing.assert_allclose(mjx.observations, reference.observations, atol=TOLERANCE, rtol=0)
    np.testing.assert_allclose(mjx.distances, reference.distances, atol=TOLERANCE, rtol=0)
    np.testing.assert_array_equal(mjx.fell, reference.fell)
