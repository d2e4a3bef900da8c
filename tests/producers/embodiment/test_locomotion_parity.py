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

from producers.embodiment.tasks.locomotion.expert import plan
from producers.embodiment.tasks.locomotion.task import make_task, sample_goals
from tests.utils.parity import assert_same, run_both

if not os.environ.get("MENAGERIE_ROOT"):
    pytest.importorskip("jax")  # with the variable set (CI) a missing JAX fails instead

pytestmark = [pytest.mark.mujoco, pytest.mark.slow, pytest.mark.usefixtures("menagerie")]


def test_same_short_trajectory_with_contacts() -> None:
    task = make_task("unitree_a1")
    goals = sample_goals(task, np.random.default_rng(0), 2)
    reference, mjx = run_both(task, goals, plan(task, goals))
    assert_same(reference, mjx)
    np.testing.assert_array_equal(mjx.fell, reference.fell)
