"""The task-frame core: the trunk reads a task's body-independent columns directly."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from producers.embodiment.policies import frozen_core as pol

CONFIG = pol.PolicyConfig(hidden=32, embedding_dim=8, trunk_depth=2, task_frame=3)


def _body(layout: pol.Layout) -> dict[str, jax.Array]:
    body = {k: jnp.asarray(v) for k, v in layout.arrays().items()}
    body["features"] = jnp.zeros(pol.N_FEATURES)
    return body


def test_layout_selects_the_frame_columns() -> None:
    layout = pol.make_layout(7, 2, task_frame=(4, 7))
    assert layout.frame.shape == (pol.OBS_PAD, 3)
    obs = pol.pad_observations(np.arange(7.0)[None])
    np.testing.assert_array_equal(obs @ layout.frame, [[4.0, 5.0, 6.0]])
    assert pol.make_layout(7, 2).frame.shape == (pol.OBS_PAD, 0)
    with pytest.raises(ValueError, match=r"task_frame: \(5, 9\) is not a column range of 7"):
        pol.make_layout(7, 2, task_frame=(5, 9))


def test_trunk_reads_the_frame_unstandardised() -> None:
    params = pol.init_params(jax.random.key(0), CONFIG)
    assert params["trunk"][0]["w"].shape == (32 + 8 + 3, 32)
    assert not pol.is_conditioned(params, 3)
    # a huge standardisation of the frame columns moves the encoder's input, not the
    # trunk's frame input: zero the encoder rows of those columns and nothing changes
    params["encoder"]["w"] = params["encoder"]["w"].at[4:7].set(0.0)
    plain = pol.make_layout(7, 2, task_frame=(4, 7))
    scaled = pol.make_layout(7, 2, obs_scale=[1, 1, 1, 1, 50, 50, 50], task_frame=(4, 7))
    obs = jnp.asarray(pol.pad_observations(np.random.default_rng(0).normal(size=(5, 7))))
    np.testing.assert_allclose(
        pol.apply(params, _body(plain), obs), pol.apply(params, _body(scaled), obs), atol=1e-6
    )
    # ... and the frame does reach the trunk
    moved = obs.at[:, 5].add(1.0)
    assert not np.allclose(
        pol.apply(params, _body(plain), obs), pol.apply(params, _body(plain), moved)
    )


def test_transfer_freezes_the_frame_reading_core() -> None:
    layout = pol.make_layout(7, 2, task_frame=(4, 7))
    rng = np.random.default_rng(1)
    obs = rng.uniform(-1, 1, size=(64, 7))
    data = pol.make_dataset(obs, np.tanh(obs[:, :2]), layout)
    source = pol.init_params(jax.random.key(2), CONFIG)
    target = pol.combine(pol.init_body(jax.random.key(3), CONFIG), source)
    train = pol.TrainConfig(steps=20, batch_size=16)
    out, _ = pol.behaviour_clone(target, data, jax.random.key(4), train, frozen=pol.CORE)
    for part in pol.CORE:
        for a, b in zip(jax.tree.leaves(out[part]), jax.tree.leaves(source[part]), strict=True):
            np.testing.assert_array_equal(a, b)
    assert not np.array_equal(out["head"]["w"], target["head"]["w"])
