"""MuJoCo C and MJX run the class tasks of issue 22 to the same short trajectory.

One task definition for both backends (the ``xp`` pattern): the arm task (gravity on, the
servos holding the arm up) and the three quadrupeds that joined the locomotion task in
v2 (spot and google_barkour_vb on its added foot spheres; anymal_b is CPU-only, see
``test_anymal_b_is_cpu_only``), batch 2, ``STEPS`` control steps, MJX in float64 (``jax_enable_x64``) so that the
gap measures the two solvers, not float32. The quadrupeds run under their experts; the
arm under small actions around home (its expert saturates servos, where the backends
differ by design, so its expert is checked on outcomes). As in ``test_locomotion_parity``, contacts
make long rollouts diverge, so the parity is over a short horizon; the humanoid task's
parity is ``test_humanoid_task.test_mjx_runs_the_same_episodes``.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from producers.embodiment.sim import backend_mujoco
from tests.utils.parity import STEPS, assert_same, run_both

if not os.environ.get("MENAGERIE_ROOT"):
    pytest.importorskip("jax")  # with the variable set (CI) a missing JAX fails instead

pytestmark = [pytest.mark.mujoco, pytest.mark.slow, pytest.mark.usefixtures("menagerie")]


def test_the_arm_task_under_gravity() -> None:
    # Small actions around home, so no servo saturates: with a saturated servo MJX's
    # implicitfast keeps the servo's velocity gain in the implicit derivative and MuJoCo C
    # drops it (test_backend_parity's docstring), which the expert's outcomes pin down next.
    from producers.embodiment.sim.rollout import Replay
    from producers.embodiment.tasks.arm.task import make_task
    from producers.embodiment.tasks.reach.task import sample_goals

    task = make_task("ur5e")
    rng = np.random.default_rng(1)
    goals = sample_goals(task, rng, 2)
    noise = 0.003 * rng.uniform(-1.0, 1.0, size=(2, STEPS, task.action_dim))
    actions = np.clip(task.body.home_action + noise, -1.0, 1.0)
    reference, mjx = run_both(task, goals, Replay(actions))
    # gravity is on: the arm sags or is held, it does not sit at home untouched
    assert np.abs(reference.qpos[:, -1] - reference.qpos[:, 0]).max() > 1e-6
    assert_same(reference, mjx)


def test_the_arm_experts_outcomes_agree() -> None:
    from producers.embodiment.tasks.arm import expert
    from producers.embodiment.tasks.arm.task import make_task
    from producers.embodiment.tasks.reach.task import sample_goals

    task = make_task("ur5e")
    goals = sample_goals(task, np.random.default_rng(0), 2)
    controller = expert.plan(task, goals)
    reference = backend_mujoco.run(task, goals, controller)
    from producers.embodiment.sim.backend_mjx import MjxRunner

    mjx = MjxRunner(task).run(goals, controller)
    np.testing.assert_array_equal(mjx.success, reference.success)
    np.testing.assert_allclose(
        mjx.final_distance, reference.final_distance, atol=0.05 * task.tolerance_m
    )


@pytest.mark.parametrize("robot", ["spot", "google_barkour_vb"])
def test_the_new_quadrupeds_with_contacts(robot: str) -> None:
    from producers.embodiment.tasks.locomotion.expert import plan
    from producers.embodiment.tasks.locomotion.task import make_task, sample_goals

    task = make_task(robot)
    goals = sample_goals(task, np.random.default_rng(0), 2)
    reference, mjx = run_both(task, goals, plan(task, goals))
    assert_same(reference, mjx)
    np.testing.assert_array_equal(mjx.fell, reference.fell)


def test_anymal_b_is_cpu_only() -> None:
    # anymal_b's model collides a cylinder with a box, a pair MJX does not implement
    # (measured with MuJoCo 4.1.0): the body runs on the MuJoCo C backend only. Should
    # MJX gain the pair, this fails and anymal_b joins the parity test above.
    from producers.embodiment.sim.backend_mjx import MjxRunner
    from producers.embodiment.tasks.locomotion.expert import plan
    from producers.embodiment.tasks.locomotion.task import make_task, sample_goals

    task = make_task("anymal_b")
    goals = sample_goals(task, np.random.default_rng(0), 2)
    with pytest.raises(NotImplementedError, match="CYLINDER.*BOX.*not implemented"):
        MjxRunner(task).run(goals, plan(task, goals), horizon=STEPS)
