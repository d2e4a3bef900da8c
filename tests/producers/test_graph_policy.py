"""The equivariant graph policy (``policies.graph``) and its experiment
(``experiments.graphpolicy``, paper §4.7), on real arms."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

import numpy as np
import pytest

if any(importlib.util.find_spec(m) is None for m in ("mujoco", "jax", "optax")):
    pytest.skip("needs MuJoCo, JAX and optax", allow_module_level=True)

import jax
import jax.numpy as jnp
import mujoco

from producers.embodiment.experiments import graphpolicy
from producers.embodiment.policies import frozen_core as pol
from producers.embodiment.policies import graph, transfer
from producers.embodiment.policies.transfer import Budget
from producers.embodiment.sim.robots import ROBOTS
from producers.embodiment.tasks.reach.task import make_task

pytestmark = pytest.mark.mujoco

TINY = Budget(n_eval=6, loo_demos_per_body=4, loo_steps=40, loo_batch_per_body=16)
SMALL = graph.GraphConfig(hidden=16, rounds=2)


@pytest.fixture(autouse=True)
def _models(menagerie_root: Path | None) -> None:
    """Models through MENAGERIE_ROOT, as the package loads them."""


def _arrays(g: graph.BodyGraph) -> dict[str, jax.Array]:
    return {k: jnp.asarray(v) for k, v in g.arrays().items()}


def _obs(robot: str, b: int = 5, seed: int = 0) -> jax.Array:
    task = make_task(robot)
    rng = np.random.default_rng(seed)
    return jnp.asarray(pol.pad_observations(rng.uniform(-1, 1, (b, task.obs_dim))))


def _equal(a: Any, b: Any) -> bool:
    la, lb = jax.tree.leaves(a), jax.tree.leaves(b)
    return len(la) == len(lb) and all(np.array_equal(x, y) for x, y in zip(la, lb, strict=True))


def test_arms_are_the_fixed_base_arms() -> None:
    arms = [r.name for r in ROBOTS if r.robot_class == "arm"]
    assert len(arms) == 14 and len(graphpolicy.ARMS) == 13
    assert set(arms) - set(graphpolicy.ARMS) == {"stanford_tidybot"}
    assert all(r.base_type == "fixed" for r in ROBOTS if r.name in graphpolicy.ARMS)


def test_graph_of_ur5e_matches_the_mujoco_model() -> None:
    task = make_task("ur5e")
    body, model = task.body, task.model
    g = graph.body_graph(task)
    assert g.n_real == 7 and g.n_nodes == graph.N_NODES  # six joints and the effector
    assert g.parent.tolist() == [-1, 0, 1, 2, 3, 4, 5, -1]
    assert g.node_mask.tolist() == [1] * 7 + [0]
    assert g.actuated.tolist() == [1] * 6 + [0, 0]
    assert g.actuator[:6].tolist() == list(range(6))
    assert g.pos_index[:6].tolist() == list(range(6))
    assert g.vel_index[:6].tolist() == list(range(6, 12))
    assert g.broadcast_index.tolist() == list(range(12, 18))
    d = g.descriptors
    # Axis in the parent's frame, from the body quaternions and the joints' local axes.
    data = mujoco.MjData(model)
    data.qpos[:] = body.home_qpos
    mujoco.mj_kinematics(model, data)

    def rot(b: int) -> np.ndarray:
        m = np.empty(9)
        mujoco.mju_quat2Mat(m, data.xquat[b])
        return m.reshape(3, 3)

    for j in range(6):
        world = rot(model.jnt_bodyid[j]) @ model.jnt_axis[j]
        parent = body.base_rot if j == 0 else rot(model.jnt_bodyid[j - 1])
        np.testing.assert_allclose(d[j, 0:3], parent.T @ world, atol=1e-6)
    # The offsets from joint 1 to the effector add up to the chain's reach.
    np.testing.assert_allclose(np.linalg.norm(d[1:7, 3:6], axis=1).sum(), 1.0, rtol=1e-6)
    half = 0.5 * (body.joint_high[:6] - body.joint_low[:6])
    np.testing.assert_allclose(d[:6, 6], half / np.pi, rtol=1e-6)
    np.testing.assert_array_equal(d[:6, 9:12], np.tile([1.0, 0.0, 0.0], (6, 1)))  # hinge, gear 1
    k, i = body.stiffness[:6], body.inertia[:6]
    np.testing.assert_allclose(d[:6, 12], np.sqrt(k / i) * task.control_dt, rtol=1e-5)
    assert d[:6, 14].tolist() == [0] * 6 and d[6, 14] == 1.0
    np.testing.assert_array_equal(d[6, [0, 1, 2, 6, 7, 8, 9, 10, 11, 12, 13]], 0.0)
    assert not d[7].any()


def test_panda_fingers_are_not_nodes_and_hold() -> None:
    task = make_task("panda")
    g = graph.body_graph(task)
    assert g.n_real == 8 and g.nu == 8 and 7 not in g.actuator[:7].tolist()
    actions = graph.full_action(g, np.full((2, g.n_nodes), 0.3))
    np.testing.assert_array_equal(actions[:, :7], 0.3)
    np.testing.assert_array_equal(actions[:, 7], task.body.home_action[7])


def test_padded_nodes_change_nothing() -> None:
    task = make_task("kinova_gen3")
    params = graph.init_params(jax.random.key(0), SMALL)
    obs = _obs("kinova_gen3")
    tight = graph.apply(params, _arrays(graph.body_graph(task, 8)), obs)
    wide = graph.apply(params, _arrays(graph.body_graph(task, 13)), obs)
    np.testing.assert_array_equal(np.asarray(wide)[:, :8], np.asarray(tight))
    assert not np.asarray(wide)[:, 8:].any()


def _renumbered(arrays: dict[str, jax.Array], perm: np.ndarray) -> dict[str, jax.Array]:
    """The same tree with node ``perm[i]`` moved to position ``i``."""
    inverse = np.argsort(perm)
    out = {k: jnp.asarray(np.asarray(v)[perm]) for k, v in arrays.items() if k != "broadcast_index"}
    parent = np.asarray(arrays["parent"])[perm]
    out["parent"] = jnp.asarray(np.where(parent >= 0, inverse[np.maximum(parent, 0)], -1))
    out["broadcast_index"] = arrays["broadcast_index"]
    return out


def test_renumbering_nodes_permutes_the_outputs() -> None:
    params = graph.init_params(jax.random.key(1), SMALL)
    # A tree with siblings: the ur5e's first node gets a second child branch (nodes 1 and
    # 4 are siblings); every descriptor differs, so a swap would show.
    arrays = {k: np.array(v) for k, v in graph.graph_of("ur5e").arrays().items()}
    arrays["parent"] = np.array([-1, 0, 1, 2, 0, 4, 5, -1], np.int32)
    arrays["descriptors"] = np.random.default_rng(0).normal(size=arrays["descriptors"].shape)
    arrays["descriptors"] = arrays["descriptors"].astype(np.float32)
    base = {k: jnp.asarray(v) for k, v in arrays.items()}
    obs = _obs("ur5e")
    out = np.asarray(graph.apply(params, base, obs))
    siblings = np.array([0, 4, 5, 6, 1, 2, 3, 7])  # the two branches swapped
    rng = np.random.default_rng(2)
    for perm in (siblings, rng.permutation(8), rng.permutation(8)):
        moved = np.asarray(graph.apply(params, _renumbered(base, perm), obs))
        np.testing.assert_allclose(moved, out[:, perm], rtol=1e-5, atol=1e-6)
    # The renumbering is not a no-op: the outputs differ position by position.
    assert not np.allclose(out[:, siblings], out)


def test_one_weight_set_drives_two_different_arms() -> None:
    params = graph.init_params(jax.random.key(2), SMALL)
    before = jax.tree.map(np.array, params)
    for robot, nu in (("ur5e", 6), ("panda", 8)):
        task = make_task(robot)
        fn = graph.policy_fn(params, graph.graph_of(robot))
        obs = np.random.default_rng(0).uniform(-1, 1, (4, task.obs_dim))
        a = fn(obs)
        assert a.shape == (4, nu) and np.all(np.isfinite(a)) and np.all(np.abs(a) <= 1)
    assert _equal(params, before)


def test_init_and_training_are_deterministic_given_the_key() -> None:
    assert _equal(
        graph.init_params(jax.random.key(3), SMALL), graph.init_params(jax.random.key(3), SMALL)
    )
    assert not _equal(
        graph.init_params(jax.random.key(3), SMALL), graph.init_params(jax.random.key(4), SMALL)
    )
    arms = ["ur5e", "robotstudio_so101"]
    data = [transfer.demonstrations(a, 0, 3, "source", 0.1) for a in arms]
    graphs = [graph.graph_of(a) for a in arms]
    train = graph.TrainConfig(steps=5, batch_per_body=8)
    params = graph.init_params(jax.random.key(5), SMALL)
    first = graph.behaviour_clone(params, graphs, data, jax.random.key(6), train)
    second = graph.behaviour_clone(params, graphs, data, jax.random.key(6), train)
    other = graph.behaviour_clone(params, graphs, data, jax.random.key(7), train)
    assert _equal(first, second)
    assert not _equal(first[0], other[0])


def test_training_lowers_the_cloning_loss_on_a_mix_of_arms() -> None:
    arms = ["ur5e", "panda", "robotstudio_so101"]
    data = [transfer.demonstrations(a, 0, 6, "source", 0.1) for a in arms]
    graphs = [graph.graph_of(a) for a in arms]
    obs = [d.obs for d in data]
    labels = [graph.node_labels(g, d.act) for g, d in zip(graphs, data, strict=True)]
    params = graph.init_params(jax.random.key(8), SMALL)
    before = graph.loss(params, graphs, obs, labels)
    fitted, losses = graph.behaviour_clone(
        params, graphs, data, jax.random.key(9), graph.TrainConfig(steps=150, batch_per_body=32)
    )
    after = graph.loss(fitted, graphs, obs, labels)
    assert losses.shape == (150,)
    assert after < 0.7 * before, (before, after)


def test_items_leave_one_arm_out() -> None:
    triples = graphpolicy.items(graphpolicy.ARMS, [0, 1, 2], {"n_eval": 5})
    assert len(triples) == 39
    unit, seed, params = triples[14]
    assert seed == 1 and unit == {"heldout": graphpolicy.ARMS[1]}
    assert params["budget"] == {"n_eval": 5}
    assert params["sources"] == [a for a in graphpolicy.ARMS if a != unit["heldout"]]
    assert len(params["sources"]) == 12
    with pytest.raises(ValueError, match=r"bodies: \['go2'\] are not fixed-base arms"):
        graphpolicy.items(["ur5e", "go2"], [0], {})
    with pytest.raises(ValueError, match="bodies: leave-one-out needs at least 2 arms"):
        graphpolicy.items(["ur5e"], [0], {})


def test_covariates_are_the_distances_to_the_training_arms() -> None:
    features = {a: np.full(13, float(i)) for i, a in enumerate(graphpolicy.ARMS)}
    heldout = graphpolicy.ARMS[3]
    sources = graphpolicy.training_arms(heldout)
    out = graphpolicy.covariates({"heldout": heldout}, sources, features)
    gaps = [abs(i - 3) * np.sqrt(13) for i in range(13) if i != 3]
    assert out == {
        "mean_distance": pytest.approx(np.mean(gaps), abs=1e-8),
        "nn_distance": pytest.approx(np.sqrt(13), abs=1e-8),
        "target_class": "arm",
    }
    assert set(out) == set(graphpolicy.SPEC.covariates)


def test_a_smoke_item_end_to_end() -> None:
    heldout, sources = "robotstudio_so101", ["ur5e", "ufactory_lite6", "panda"]
    out = graphpolicy.measures({"heldout": heldout}, 0, TINY, sources)
    assert set(out) == set(graphpolicy.SPEC.measures)
    assert 0.0 <= out["success_zero_shot"] <= 1.0
    assert out["success_zero_shot"] * TINY.n_eval == pytest.approx(
        round(out["success_zero_shot"] * TINY.n_eval)
    )
    assert out["success_baseline"] == 0.0 and out["n_eval"] == TINY.n_eval
    assert graphpolicy.measures({"heldout": heldout}, 0, TINY, sources) == out
    with pytest.raises(ValueError, match="sources: expected fixed-base arms other than"):
        graphpolicy.measures({"heldout": heldout}, 0, TINY, [heldout, "ur5e"])
    with pytest.raises(ValueError, match="sources: expected fixed-base arms other than"):
        graphpolicy.measures({"heldout": heldout}, 0, TINY, ["go2"])
