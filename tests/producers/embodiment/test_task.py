from __future__ import annotations

import mujoco
import numpy as np
import pytest

from producers.embodiment.sim import backend_mujoco
from producers.embodiment.sim.robots import ROBOTS, load_model
from producers.embodiment.sim.rollout import Replay
from producers.embodiment.sim.task_model import build_task_model
from producers.embodiment.sim.welding import EFFECTOR_SITE
from producers.embodiment.tasks.reach.task import (
    ReachConfig,
    action_to_ctrl,
    home_effector,
    make_task,
    observe,
    sample_goals,
    target_to_action,
)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("control_hz", 0.0, "control_hz: must be positive"),
        ("horizon", 0, "horizon: must be at least 1"),
        ("tolerance", -1.0, "tolerance: must be positive"),
        ("goal_spread", 1.5, r"goal_spread: must be in \(0, 1\]"),
        ("min_goal_distance", -1.0, "min_goal_distance: must be non-negative"),
    ],
)
def test_config_validation(field: str, value: float, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        ReachConfig(**{field: value})


@pytest.mark.parametrize("robot", [r.name for r in ROBOTS])
@pytest.mark.mujoco
@pytest.mark.usefixtures("menagerie")
def test_task_model_is_welded_and_contact_free(robot: str) -> None:
    body = build_task_model(robot)
    m = body.model
    assert not (m.jnt_type == mujoco.mjtJoint.mjJNT_FREE).any()
    assert m.nq == m.nv
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY
    assert not m.geom_contype.any() and not m.geom_conaffinity.any()
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.site(EFFECTOR_SITE).id == body.effector_site
    # Every joint actuator is a position servo.
    ids = body.joint_actuators
    assert (m.actuator_biastype[ids] == mujoco.mjtBias.mjBIAS_AFFINE).all()
    assert (m.actuator_biasprm[ids, 1] < 0).all() and (m.actuator_gainprm[ids, 0] > 0).all()
    assert np.all((body.joint_low <= body.home_qpos) & (body.home_qpos <= body.joint_high))
    assert np.all(body.joint_high - body.joint_low <= 2 * np.pi + 1e-9)
    assert body.reach > 0 and len(body.chain) >= 3


@pytest.mark.mujoco
@pytest.mark.usefixtures("menagerie")
def test_welding_specifics() -> None:
    tidy = build_task_model("stanford_tidybot").model
    names = {tidy.joint(j).name for j in range(tidy.njnt)}
    assert not names & {"joint_x", "joint_y", "joint_th"}
    assert tidy.nu == load_model("stanford_tidybot").nu - 3
    go2 = build_task_model("go2")
    # Torque motors became PD servos that keep the motor's torque limit.
    np.testing.assert_allclose(
        go2.model.actuator_forcerange[:3, 1], load_model("go2").actuator_ctrlrange[:3, 1]
    )
    assert build_task_model("unitree_z1").timestep_divisor == 5
    assert make_task("unitree_z1").n_substeps == 125


@pytest.mark.parametrize("robot", ["ur5e", "unitree_go1", "toddlerbot_2xc"])
@pytest.mark.mujoco
@pytest.mark.usefixtures("menagerie")
def test_goals_are_deterministic_reachable_and_away_from_home(robot: str) -> None:
    task = make_task(robot)
    a = sample_goals(task, np.random.default_rng(7), 20)
    b = sample_goals(task, np.random.default_rng(7), 20)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, sample_goals(task, np.random.default_rng(8), 20))
    away = np.linalg.norm(a - home_effector(task), axis=1)
    assert (away >= task.config.min_goal_distance * task.tolerance_m).all()
    assert (away <= 2 * task.body.reach).all()


@pytest.mark.mujoco
@pytest.mark.usefixtures("menagerie")
def test_actions_round_trip() -> None:
    task = make_task("panda")
    b = task.body
    actions = np.random.default_rng(0).uniform(-1, 1, size=(4, task.action_dim))
    targets = action_to_ctrl(task, actions) / b.ctrl_scale
    np.testing.assert_allclose(target_to_action(task, targets), actions, atol=1e-12)
    np.testing.assert_allclose(
        action_to_ctrl(task, np.full((1, task.action_dim), 9.0))[0] / b.ctrl_scale, b.target_high
    )


@pytest.mark.parametrize("robot", ["panda", "go2", "toddlerbot_2xm"])
@pytest.mark.mujoco
@pytest.mark.usefixtures("menagerie")
def test_home_action_holds_home(robot: str) -> None:
    task = make_task(robot)
    goals = sample_goals(task, np.random.default_rng(0), 2)
    hold = np.broadcast_to(task.body.home_action, (2, 5, task.action_dim)).copy()
    rollout = backend_mujoco.run(task, goals, Replay(hold), horizon=5)
    chain = task.body.actuator_joint[task.body.chain]
    np.testing.assert_allclose(rollout.qpos[:, -1, chain], rollout.qpos[:, 0, chain], atol=1e-3)
    assert not rollout.success.any()  # goals start at least two tolerances away


@pytest.mark.mujoco
@pytest.mark.usefixtures("menagerie")
def test_observation_layout() -> None:
    task = make_task("ur10e")
    b = task.body
    n = b.n
    eff = home_effector(task)[None]
    goal = eff + b.reach * b.base_rot[:, 0]  # one reach along the base's x axis
    obs = observe(task, b.home_qpos[None], np.zeros((1, n)), eff, goal)
    assert obs.shape == (1, task.obs_dim) == (1, 2 * n + 6)
    mid, half = (b.joint_high + b.joint_low) / 2, (b.joint_high - b.joint_low) / 2
    np.testing.assert_allclose(obs[0, :n], (b.home_qpos - mid) / half)
    np.testing.assert_array_equal(obs[0, n : 2 * n], np.zeros(n))
    np.testing.assert_allclose(obs[0, 2 * n : 2 * n + 3], [1.0, 0.0, 0.0], atol=1e-12)
