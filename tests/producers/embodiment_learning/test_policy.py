"""The network and behaviour cloning on synthetic data (no simulation)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from producers.embodiment.policies import frozen_core as pol

CONFIG = pol.PolicyConfig(hidden=32, embedding_dim=8, trunk_depth=2)
TRAIN = pol.TrainConfig(steps=200, batch_size=64, learning_rate=3e-3)


def _linear_data(obs_dim: int, act_dim: int, n: int, seed: int) -> pol.Dataset:
    rng = np.random.default_rng(seed)
    obs = rng.uniform(-1, 1, size=(n, obs_dim))
    act = 0.5 * np.tanh(obs @ rng.normal(size=(obs_dim, act_dim)) / np.sqrt(obs_dim))
    return pol.make_dataset(obs, act, pol.make_layout(obs_dim, act_dim))


def _leaves_equal(a: pol.Params, b: pol.Params) -> bool:
    la, lb = jax.tree.leaves(a), jax.tree.leaves(b)
    return len(la) == len(lb) and all(np.array_equal(x, y) for x, y in zip(la, lb, strict=True))


def _body(layout: pol.Layout, features: np.ndarray | None = None) -> dict[str, jax.Array]:
    body = {k: jnp.asarray(v) for k, v in layout.arrays().items()}
    body["features"] = jnp.zeros(pol.N_FEATURES) if features is None else jnp.asarray(features)
    return body


def test_params_have_the_four_parts_at_padded_shapes() -> None:
    params = pol.init_params(jax.random.key(0), CONFIG)
    assert set(params) == set(pol.PARTS)
    assert params["encoder"]["w"].shape == (pol.OBS_PAD, 32)
    assert params["head"]["w"].shape == (32, pol.ACT_PAD)
    assert params["trunk"][0]["w"].shape == (32 + 8, 32)
    assert params["embedding"].shape == (8,)
    assert not pol.is_conditioned(params)
    conditioned = pol.init_params(jax.random.key(0), pol.PolicyConfig(32, 8, 2, conditioned=True))
    assert conditioned["trunk"][0]["w"].shape == (32 + 8 + pol.N_FEATURES, 32)
    assert pol.is_conditioned(conditioned)


def test_padding_rows_change_nothing() -> None:
    layout = pol.make_layout(5, 3)
    params = pol.init_params(jax.random.key(1), CONFIG)
    obs = jnp.asarray(pol.pad_observations(np.random.default_rng(0).normal(size=(4, 5))))
    out = pol.apply(params, _body(layout), obs)
    poked = {**params, "encoder": {**params["encoder"]}}
    poked["encoder"]["w"] = params["encoder"]["w"].at[5:].set(7.0)
    np.testing.assert_array_equal(out, pol.apply(poked, _body(layout), obs))


def test_skip_adds_the_chain_joint_position() -> None:
    with_skip = pol.make_layout(4, 2, [(1, 0)])
    without = pol.make_layout(4, 2)
    params = pol.init_params(jax.random.key(2), CONFIG)
    obs = jnp.asarray(pol.pad_observations(np.array([[0.1, 0.4, -0.2, 0.3]])))
    diff = pol.apply(params, _body(with_skip), obs) - pol.apply(params, _body(without), obs)
    np.testing.assert_allclose(np.asarray(diff)[0, :2], [0.4, 0.0], atol=1e-6)


def test_behaviour_cloning_fits_and_is_deterministic() -> None:
    data = _linear_data(6, 3, 256, seed=0)
    params = pol.init_params(jax.random.key(3), CONFIG)
    out, losses = pol.behaviour_clone(params, data, jax.random.key(4), TRAIN)
    assert losses.shape == (TRAIN.steps,)
    assert losses[-20:].mean() < 0.1 * losses[:5].mean()
    again, losses_again = pol.behaviour_clone(params, data, jax.random.key(4), TRAIN)
    assert _leaves_equal(out, again)
    np.testing.assert_array_equal(losses, losses_again)


def test_frozen_core_is_bit_identical_and_the_rest_moves() -> None:
    data = _linear_data(6, 3, 256, seed=1)
    params = pol.init_params(jax.random.key(5), CONFIG)
    out, _ = pol.behaviour_clone(params, data, jax.random.key(6), TRAIN, frozen=pol.CORE)
    for part in pol.CORE:
        assert _leaves_equal(out[part], params[part]), part
    for part in pol.BODY:
        assert not _leaves_equal(out[part], params[part]), part


def test_stacked_bodies_share_one_core() -> None:
    datasets = [_linear_data(6, 3, 256, seed=2), _linear_data(9, 2, 256, seed=3)]
    config = pol.PolicyConfig(32, 8, 2, conditioned=True)
    core = pol.init_core(jax.random.key(7), config)
    bodies = [pol.init_body(jax.random.key(8 + k), config) for k in range(2)]
    params = {**core, **pol.stack_bodies(bodies)}
    features = np.eye(2, pol.N_FEATURES)
    out, losses = pol.behaviour_clone_stacked(
        params, datasets, jax.random.key(9), TRAIN, features=features
    )
    assert out["encoder"]["w"].shape == (2, pol.OBS_PAD, 32)
    assert losses[-20:].mean() < losses[:5].mean()
    one = pol.unstack_body(out, 1)
    assert one["encoder"]["w"].shape == (pol.OBS_PAD, 32)
    assert one["trunk"] is out["trunk"]


def test_a_narrow_encoder_feeds_the_trunk_and_the_head_keeps_the_interface() -> None:
    config = pol.PolicyConfig(32, 8, 2, encoder_width=5)
    params = pol.init_params(jax.random.key(11), config)
    assert params["encoder"]["w"].shape == (pol.OBS_PAD, 5)
    assert params["trunk"][0]["w"].shape == (5 + 8, 32)
    assert pol.PolicyConfig(32, 8, 2, task_frame=3, encoder_width=5).trunk_input == 5 + 8 + 3
    assert params["trunk"][-1]["w"].shape == (32, 32)
    assert params["head"]["w"].shape == (32, pol.ACT_PAD)
    data = _linear_data(6, 3, 256, seed=12)
    out, losses = pol.behaviour_clone(params, data, jax.random.key(13), TRAIN)
    assert losses[-20:].mean() < losses[:5].mean()
    # 0, the default, is the interface: the networks built before the field existed
    assert pol.PolicyConfig(32, 8, 2).code_width == 32
    with pytest.raises(ValueError, match="encoder_width: must be non-negative, got -1"):
        pol.PolicyConfig(encoder_width=-1)


def test_errors_name_the_parameter() -> None:
    data = _linear_data(6, 3, 64, seed=4)
    params = pol.init_params(jax.random.key(10), CONFIG)
    with pytest.raises(ValueError, match="frozen: unknown parts"):
        pol.behaviour_clone(params, data, jax.random.key(0), TRAIN, frozen=frozenset({"torso"}))
    with pytest.raises(ValueError, match="datasets: every body needs the same number"):
        stacked = {**params, **pol.stack_bodies([params, params])}
        pol.behaviour_clone_stacked(
            stacked, [data, _linear_data(6, 3, 65, seed=5)], jax.random.key(0), TRAIN
        )
    with pytest.raises(ValueError, match="features: expected shape"):
        pol.behaviour_clone(params, data, jax.random.key(0), TRAIN, features=np.zeros(3))
    with pytest.raises(ValueError, match="act_dim: must be in"):
        pol.make_layout(4, pol.ACT_PAD + 1)
    with pytest.raises(ValueError, match="observations, actions: expected last dimensions"):
        pol.make_dataset(np.zeros((2, 5)), np.zeros((2, 3)), pol.make_layout(6, 3))
    with pytest.raises(ValueError, match="steps: must be at least 1"):
        pol.TrainConfig(steps=0)
