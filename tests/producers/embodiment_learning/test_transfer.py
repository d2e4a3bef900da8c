"""Source training, transfer, scratch and the experiment items, on real bodies."""

from __future__ import annotations

from typing import Any

import jax
import numpy as np
import pytest

from producers.embodiment.experiments import loo, pairwise
from producers.embodiment.policies import frozen_core as pol
from producers.embodiment.policies import transfer
from producers.embodiment.policies.transfer import Budget
from producers.embodiment.tasks.reach import episodes, expert
from producers.embodiment.tasks.reach.task import make_task

pytestmark = pytest.mark.mujoco

# Tiny sizes: these tests check plumbing, not learning.
TINY = Budget(
    n_source=6,
    n_adapt=4,
    n_eval=6,
    hidden=32,
    embedding_dim=8,
    batch_size=64,
    source_steps=20,
    adapt_steps=20,
    loo_demos_per_body=4,
    loo_steps=20,
    loo_batch_per_body=32,
)
ARM, OTHER_ARM, QUADRUPED = "robotstudio_so101", "ufactory_lite6", "spot"
# Many demonstrations, the full network: cloning should nearly match the expert.
MANY = Budget(n_source=300, source_steps=3000)
BC_FRACTION_OF_EXPERT = 0.8


def _equal(a: Any, b: Any) -> bool:
    la, lb = jax.tree.leaves(a), jax.tree.leaves(b)
    return len(la) == len(lb) and all(np.array_equal(x, y) for x, y in zip(la, lb, strict=True))


@pytest.mark.slow
@pytest.mark.parametrize(
    "robot", ["agilex_piper", "spot", "unitree_h1"]
)  # arm, quadruped, humanoid
def test_cloning_many_demonstrations_approaches_the_expert(robot: str) -> None:
    goals = transfer.evaluation_goals(robot, 0, MANY.n_eval)
    task = make_task(robot)
    expert_success = episodes.run_controller(task, goals, expert.plan(task, goals)).success.mean()
    cloned = transfer.evaluate(transfer.train_source(robot, 0, MANY), robot, goals)
    assert cloned >= BC_FRACTION_OF_EXPERT * expert_success, (robot, cloned, expert_success)


def test_transfer_keeps_the_source_core_bit_identical() -> None:
    source = transfer.train_source(ARM, 0, TINY)
    moved = transfer.transfer(source, OTHER_ARM, 0, budget=TINY)
    for part in pol.CORE:
        assert _equal(moved[part], source[part]), part
    fresh = transfer.scratch(OTHER_ARM, 0, budget=TINY)
    for part in pol.BODY:
        assert not _equal(moved[part], source[part]), part
        assert not _equal(moved[part], fresh[part]), part


def test_transfer_and_scratch_are_scored_on_the_same_goals(monkeypatch: pytest.MonkeyPatch) -> None:
    transfer.clear_caches()
    seen: list[np.ndarray] = []
    real = transfer.evaluate

    def spy(params: Any, target: str, goals: np.ndarray, **kw: Any) -> float:
        assert target == OTHER_ARM
        seen.append(np.array(goals))
        return real(params, target, goals, **kw)

    monkeypatch.setattr(transfer, "evaluate", spy)
    first = pairwise.pairwise_item(ARM, OTHER_ARM, 0, TINY)
    second = pairwise.pairwise_item(QUADRUPED, OTHER_ARM, 0, TINY)
    assert len(seen) == 3  # transfer from ARM, scratch (once), transfer from QUADRUPED
    expected = transfer.evaluation_goals(OTHER_ARM, 0, TINY.n_eval)
    assert expected.shape == (TINY.n_eval, 3)
    for goals in seen:
        np.testing.assert_array_equal(goals, expected)
    assert first["success_scratch"] == second["success_scratch"]
    assert first["n_eval"] == TINY.n_eval
    assert first["transfer_gain"] == first["success_transfer"] - first["success_scratch"]
    other_seed = transfer.evaluation_goals(OTHER_ARM, 1, TINY.n_eval)
    assert not np.array_equal(other_seed, expected)


def test_the_same_item_twice_gives_the_same_dict() -> None:
    transfer.clear_caches()
    first = pairwise.pairwise_item(QUADRUPED, ARM, 3, TINY)
    transfer.clear_caches()
    assert pairwise.pairwise_item(QUADRUPED, ARM, 3, TINY) == first
    assert set(first) == {"success_transfer", "success_scratch", "transfer_gain", "n_eval"}


def test_adaptation_restarts_draw_anew_and_restart_zero_is_the_one_restart_item() -> None:
    import dataclasses

    restarted = dataclasses.replace(TINY, restarts=3)
    transfer.clear_caches()
    trans, scratch = pairwise.restart_successes(ARM, OTHER_ARM, 0, restarted)
    assert len(trans) == len(scratch) == 3
    # restart 0 draws what an item without restarts draws, so old rows stay what they were
    one = pairwise.pairwise_item(ARM, OTHER_ARM, 0, TINY)
    assert (one["success_transfer"], one["success_scratch"]) == (trans[0], scratch[0])
    item = pairwise.pairwise_item(ARM, OTHER_ARM, 0, restarted)
    assert item["success_transfer"] == sum(trans) / 3
    assert item["success_scratch"] == sum(scratch) / 3
    assert item["n_eval"] == TINY.n_eval  # episodes per policy; every restart shares the goals
    # a later restart: new demonstrations and a new encoder/head under the same frozen core
    source = transfer.train_source(ARM, 0, restarted)
    first = transfer.transfer(source, OTHER_ARM, 0, budget=restarted)
    second = transfer.transfer(source, OTHER_ARM, 0, budget=restarted, restart=1)
    for part in pol.CORE:
        assert _equal(second[part], source[part]), part
    for part in pol.BODY:
        assert not _equal(second[part], first[part]), part
    demos = [
        transfer.demonstrations(OTHER_ARM, 0, 4, role, 0.1) for role in ("adapt", "adapt#restart1")
    ]
    assert not np.array_equal(demos[0].obs, demos[1].obs)
    assert transfer.restart_purpose("adapt-batches", 0) == "adapt-batches"
    assert transfer.restart_purpose("adapt-batches", 2) == "adapt-batches#restart2"
    with pytest.raises(ValueError, match="restart: must be a non-negative integer"):
        transfer.restart_purpose("adapt", -1)
    with pytest.raises(ValueError, match="restarts: must be positive"):
        Budget(restarts=0)
    # 1, the default, is not written: the protocols of every earlier budget stay
    assert "restarts" not in TINY.to_dict()
    assert restarted.to_dict()["restarts"] == 3
    assert Budget.from_dict(restarted.to_dict(), base=TINY) == restarted


def test_leave_one_out_item_is_deterministic() -> None:
    bodies = (ARM, OTHER_ARM, QUADRUPED)
    # A stand-in for features.py's normalised vectors: any fixed 13-vector per body.
    features = {b: np.linspace(-1, 1, pol.N_FEATURES) * (i + 1) for i, b in enumerate(bodies)}
    sources = [ARM, QUADRUPED]
    transfer.clear_caches()
    first = loo.loo_item(OTHER_ARM, 0, TINY, features, sources=sources)
    transfer.clear_caches()
    assert loo.loo_item(OTHER_ARM, 0, TINY, features, sources=sources) == first
    assert set(first) == {"success_fewshot", "success_scratch", "transfer_gain", "n_eval"}
    assert 0.0 <= first["success_fewshot"] <= 1.0
    with pytest.raises(ValueError, match="features: no vector for \\['spot'\\]"):
        loo.loo_item(
            OTHER_ARM, 0, TINY, {ARM: features[ARM], OTHER_ARM: features[ARM]}, sources=sources
        )
    with pytest.raises(ValueError, match="sources: need at least one body other than"):
        loo.loo_item(OTHER_ARM, 0, TINY, features, sources=[OTHER_ARM])


def test_budget_validation() -> None:
    with pytest.raises(ValueError, match="n_adapt: must be positive"):
        Budget(n_adapt=0)
    with pytest.raises(ValueError, match="demo_noise: must be non-negative"):
        Budget(demo_noise=-0.1)
    with pytest.raises(ValueError, match="budget: unknown fields \\['steps'\\]"):
        Budget.from_dict({"steps": 3})
    assert Budget.from_dict(TINY.to_dict()) == TINY
    with pytest.raises(ValueError, match="interface: must be non-negative"):
        Budget(interface=-1)


def test_a_budget_may_narrow_the_interface_and_old_protocols_stay() -> None:
    from producers.embodiment.policies.transfer import FULL, policy_config

    # 0, the default, is the task's own and is not written, so the protocols recorded
    # before the field existed are the ones a budget that never sets it still gives
    assert "interface" not in FULL.to_dict()
    assert policy_config(FULL, "arm").interface == 16
    narrow = Budget.from_dict({"interface": 8})
    assert narrow.to_dict()["interface"] == 8
    assert Budget.from_dict(narrow.to_dict()) == narrow
    assert policy_config(narrow, "arm").interface == 8


def test_a_budget_may_set_the_task_frame_and_the_encoder_width_and_old_protocols_stay() -> None:
    from producers.embodiment.policies.transfer import FULL, layout_of, policy_config

    for name in ("task_frame", "encoder_width"):
        assert name not in FULL.to_dict()  # 0, the family's, is not written
        with pytest.raises(ValueError, match=f"{name}: must be non-negative"):
            Budget(**{name: -1})
    assert policy_config(FULL, "locomotion").task_frame == 0
    assert policy_config(FULL, "locomotion").code_width == 128
    variant = Budget.from_dict({"task_frame": 14, "encoder_width": 64})
    assert {k: variant.to_dict()[k] for k in ("task_frame", "encoder_width")} == {
        "task_frame": 14,
        "encoder_width": 64,
    }
    assert Budget.from_dict(variant.to_dict()) == variant
    config = policy_config(variant, "locomotion")
    assert (config.task_frame, config.code_width, config.body_width) == (14, 64, 128)
    assert config.trunk_input == 64 + 16 + 14
    # the frame is the observation's last 14 columns (2 nu + 14 numbers: the
    # body-independent block), read by the trunk and hidden from the encoder
    own, framed = layout_of("spot", "locomotion"), layout_of("spot", "locomotion", 14)
    dim = own.obs_dim
    assert own.frame.shape[1] == 0 and framed.frame.shape == (pol.OBS_PAD, 14)
    assert np.array_equal(np.argmax(framed.frame, axis=0), np.arange(dim - 14, dim))
    assert np.all(framed.obs_scale[dim - 14 : dim] == 0)
    assert np.array_equal(framed.obs_scale[: dim - 14], own.obs_scale[: dim - 14])
    with pytest.raises(ValueError, match="budget.task_frame: 99 columns, but the observation"):
        layout_of("spot", "locomotion", 99)


def test_task_families_key_their_draws_apart_and_leave_reach_unprefixed() -> None:
    from producers.embodiment.tasks.family import FAMILIES, family

    assert FAMILIES == ("reach", "locomotion", "arm", "humanoid")
    # reach's purposes are the ones every committed row was drawn with
    assert family("reach").purpose("source-demos") == "source-demos"
    assert family("locomotion").purpose("source-demos") == "locomotion/source-demos"
    assert family("reach").version == "reach.v1"
    assert family("locomotion").version == "locomotion.v2"
    assert family("arm").purpose("source-demos") == "arm/source-demos"
    assert family("arm").version == "arm.v1"
    # only the arm task's policy reads a task frame through a thin interface
    assert (transfer.frame_width("reach"), transfer.frame_width("arm")) == (0, 9)
    assert (family("reach").interface, family("arm").interface) == (0, 16)
    with pytest.raises(ValueError, match="task: 'swim' is not one of"):
        family("swim")


def test_locomotion_goals_are_keyed_by_the_family_and_lie_on_the_floor() -> None:
    reach = transfer.evaluation_goals("go2", 0, 4)
    walk = transfer.evaluation_goals("go2", 0, 4, "locomotion")
    assert walk.shape == (4, 3) and not np.array_equal(walk, reach)
    assert np.array_equal(walk, transfer.evaluation_goals("go2", 0, 4, "locomotion"))
    assert np.allclose(walk[:, 2], walk[0, 2])  # one height: the targets are on the floor
