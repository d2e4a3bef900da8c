"""The frozen-core policy (paper section 3.2) and behaviour cloning, in JAX + optax.

One body's actor is the pytree ``{"encoder", "embedding", "trunk", "head"}``:

    h = silu(obs @ W_enc + b_enc)                  per-morphology encoder
    z = [h, embedding (, frame) (, features)]      skill embedding (+ task frame, + 13 features)
    z = silu(z @ W_i + b_i), i = 1..depth          shared trunk
    a = obs @ skip + tanh(z @ W_head + b_head)     per-morphology head

``trunk`` and ``embedding`` are the transfer-bearing core; ``encoder`` and
``head`` belong to one body. In the *conditioned* variant the trunk also sees
the body's normalised morphology vector. Where a task's observation carries a
body-independent task frame (the arm task's goal and hand in the base frame,
``Layout.frame`` selects its columns), the trunk reads those columns as they are
directly beside the encoder's features, so the frozen core sees the task in the same
units on every body (docs/policy.md, "The task-frame core").

``skip`` is fixed by the body (``Layout``), not learned: it copies each
effector-chain joint's normalised position onto its actuator, whose action is
a joint target in the same normalised units. The network therefore predicts
where to move the chain *from where it is*, a feedback law whose fixed point is
the goal; predicting absolute targets instead makes every small error a
steady-state offset, and behaviour cloning then misses the 5 % tolerance on
nearly every body (docs/policy.md).

Every body is padded to ``OBS_PAD`` observation and ``ACT_PAD`` action numbers
(zeros in, a per-dimension mask on the loss), so one compiled function trains
and runs all 29 bodies. Zero inputs get zero gradient, so an encoder's padding
rows never move and change nothing.

Behaviour cloning minimises the masked mean squared error to the expert's
normalised actions with Adam (cosine-decayed step size) on minibatches drawn
with replacement, under ``jax.jit`` and ``lax.scan``. Parts named in
``frozen`` get ``optax.set_to_zero`` and never enter the update, so they come
back bit-identical. Training several bodies at once (the conditioned
multi-source pretraining) stacks their encoders, heads and data on a leading
body axis and averages the per-body losses. Everything is deterministic given
the key.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax

OBS_PAD = 96  # largest body: toddlerbot_2x*, 94 observation numbers
ACT_PAD = 32  # largest body: apptronik_apollo, 32 actuators
N_FEATURES = 13
PARTS: tuple[str, ...] = ("encoder", "embedding", "trunk", "head")
CORE: frozenset[str] = frozenset({"trunk", "embedding"})  # what transfer loads and freezes
BODY: frozenset[str] = frozenset({"encoder", "head"})

# {"encoder": {"w", "b"}, "embedding": (E,), "trunk": [{"w", "b"}, ...], "head": {"w", "b"}}
Params = dict[str, Any]


@dataclass(frozen=True)
class PolicyConfig:
    """Network sizes; ``conditioned`` adds the morphology features to the trunk input."""

    hidden: int = 128
    embedding_dim: int = 16
    trunk_depth: int = 2
    conditioned: bool = False
    task_frame: int = 0  # task-frame columns the trunk reads directly (Layout.frame)
    interface: int = 0  # width of the encoder's code and the trunk's output (0: hidden)
    encoder_width: int = 0  # width of the encoder's code alone (0: the interface's)

    def __post_init__(self) -> None:
        for name in ("hidden", "embedding_dim", "trunk_depth"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: must be at least 1, got {getattr(self, name)}")
        for name in ("task_frame", "interface", "encoder_width"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name}: must be non-negative, got {getattr(self, name)}")

    @property
    def body_width(self) -> int:
        """Where a body's own parts meet the core: the encoder's output, the head's input."""
        return self.interface or self.hidden

    @property
    def code_width(self) -> int:
        """The encoder's output, the trunk's first input block (``encoder_width`` or the
        interface)."""
        return self.encoder_width or self.body_width

    @property
    def trunk_input(self) -> int:
        cond = N_FEATURES if self.conditioned else 0
        return self.code_width + self.embedding_dim + self.task_frame + cond


@dataclass(frozen=True)
class TrainConfig:
    """Behaviour-cloning optimisation: Adam steps on minibatches (per body)."""

    steps: int = 300
    batch_size: int = 256
    learning_rate: float = 3e-3  # peak; cosine-decayed to 0 over ``steps``

    def __post_init__(self) -> None:
        if self.steps < 1:
            raise ValueError(f"steps: must be at least 1, got {self.steps}")
        if self.batch_size < 1:
            raise ValueError(f"batch_size: must be at least 1, got {self.batch_size}")
        if not self.learning_rate > 0:
            raise ValueError(f"learning_rate: must be positive, got {self.learning_rate}")


@dataclass(frozen=True, eq=False)
class Layout:
    """Where one body sits in the padded arrays; fixed by the body, never trained.

    ``act_mask (ACT_PAD,)`` is 1 on the body's ``act_dim`` actions; ``skip
    (OBS_PAD, ACT_PAD)`` copies each effector-chain joint's normalised position
    onto its actuator's action (see the module docstring); the encoder sees
    ``(obs - obs_shift) * obs_scale``, both ``(OBS_PAD,)``; ``frame (OBS_PAD, w)``
    selects the ``w`` task-frame columns the trunk reads as they are (``w`` = 0 for
    a task without one). They are not standardised: the task frame is in the same
    units on every body, and a per-body standardisation would undo that.
    """

    obs_dim: int
    act_dim: int
    act_mask: np.ndarray
    skip: np.ndarray
    obs_shift: np.ndarray
    obs_scale: np.ndarray
    frame: np.ndarray

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays ``apply`` reads, under the names it reads them by."""
        return {
            "mask": self.act_mask,
            "skip": self.skip,
            "shift": self.obs_shift,
            "scale": self.obs_scale,
            "frame": self.frame,
        }


def make_layout(
    obs_dim: int,
    act_dim: int,
    skip_pairs: Sequence[tuple[int, int]] = (),
    obs_shift: Any = None,
    obs_scale: Any = None,
    task_frame: tuple[int, int] | None = None,
) -> Layout:
    """A layout; ``skip_pairs`` lists ``(observation index, action index)`` pairs,
    ``obs_shift``, ``obs_scale`` ``(obs_dim,)`` standardise the encoder's input (default 0, 1)
    and ``task_frame`` ``(start, stop)`` names the task-frame columns the trunk reads."""
    if not 0 < obs_dim <= OBS_PAD:
        raise ValueError(f"obs_dim: must be in 1..{OBS_PAD}, got {obs_dim}")
    if not 0 < act_dim <= ACT_PAD:
        raise ValueError(f"act_dim: must be in 1..{ACT_PAD}, got {act_dim}")
    mask = np.zeros(ACT_PAD, np.float32)
    mask[:act_dim] = 1.0
    skip = np.zeros((OBS_PAD, ACT_PAD), np.float32)
    for i, a in skip_pairs:
        if not (0 <= i < obs_dim and 0 <= a < act_dim):
            raise ValueError(f"skip_pairs: ({i}, {a}) lies outside ({obs_dim}, {act_dim})")
        skip[i, a] = 1.0
    shift, scale = np.zeros(OBS_PAD, np.float32), np.ones(OBS_PAD, np.float32)
    for name, given, out in (("obs_shift", obs_shift, shift), ("obs_scale", obs_scale, scale)):
        if given is not None:
            given = np.asarray(given, np.float32)
            if given.shape != (obs_dim,) or not np.all(np.isfinite(given)):
                raise ValueError(
                    f"{name}: expected {obs_dim} finite numbers, got shape {given.shape}"
                )
            out[:obs_dim] = given
    start, stop = task_frame or (0, 0)
    if not 0 <= start <= stop <= obs_dim:
        raise ValueError(f"task_frame: ({start}, {stop}) is not a column range of {obs_dim}")
    frame = np.zeros((OBS_PAD, stop - start), np.float32)
    frame[np.arange(start, stop), np.arange(stop - start)] = 1.0
    for x in (mask, skip, shift, scale, frame):
        x.setflags(write=False)
    return Layout(obs_dim, act_dim, mask, skip, shift, scale, frame)


@dataclass(frozen=True, eq=False)
class Dataset:
    """One body's (observation, expert action) samples, padded.

    ``obs (N, OBS_PAD)`` and ``act (N, ACT_PAD)`` float32, zero past the
    layout's ``obs_dim`` / ``act_dim``.
    """

    obs: np.ndarray
    act: np.ndarray
    layout: Layout

    @property
    def size(self) -> int:
        return int(self.obs.shape[0])


def pad_observations(obs: Any) -> np.ndarray:
    """``(B, d)`` observations zero-padded to ``(B, OBS_PAD)`` float32."""
    obs = np.asarray(obs, dtype=np.float32)
    if obs.ndim != 2 or obs.shape[1] > OBS_PAD:
        raise ValueError(f"obs: expected shape (B, d <= {OBS_PAD}), got {obs.shape}")
    out = np.zeros((obs.shape[0], OBS_PAD), np.float32)
    out[:, : obs.shape[1]] = obs
    return out


def make_dataset(observations: Any, actions: Any, layout: Layout) -> Dataset:
    """A dataset from ``observations (..., obs_dim)`` and ``actions (..., act_dim)``.

    Leading axes (episodes, time) are flattened into samples.
    """
    obs = np.asarray(observations, dtype=np.float32)
    act_ = np.asarray(actions, dtype=np.float32)
    if obs.shape[:-1] != act_.shape[:-1]:
        raise ValueError(
            f"observations, actions: leading shapes differ, {obs.shape} vs {act_.shape}"
        )
    if obs.shape[-1] != layout.obs_dim or act_.shape[-1] != layout.act_dim:
        raise ValueError(
            f"observations, actions: expected last dimensions ({layout.obs_dim}, "
            f"{layout.act_dim}), got ({obs.shape[-1]}, {act_.shape[-1]})"
        )
    padded_act = np.zeros((int(np.prod(act_.shape[:-1])), ACT_PAD), np.float32)
    padded_act[:, : layout.act_dim] = act_.reshape(-1, layout.act_dim)
    padded_obs = pad_observations(obs.reshape(-1, layout.obs_dim))
    for x in (padded_obs, padded_act):
        x.setflags(write=False)
    return Dataset(padded_obs, padded_act, layout)


def _dense(key: jax.Array, n_in: int, n_out: int, scale: float = 1.0) -> dict[str, jax.Array]:
    # LeCun-normal weights (variance scale^2 / fan-in), zero bias.
    w = jax.random.normal(key, (n_in, n_out), jnp.float32) * (scale / np.sqrt(n_in))
    return {"w": w, "b": jnp.zeros((n_out,), jnp.float32)}


def init_body(key: jax.Array, config: PolicyConfig) -> Params:
    """A fresh ``{"encoder", "head"}`` for one body (padded shapes)."""
    k_enc, k_head = jax.random.split(key)
    # A small head starts the policy near "hold the chain where it is".
    return {
        "encoder": _dense(k_enc, OBS_PAD, config.code_width),
        "head": _dense(k_head, config.body_width, ACT_PAD, scale=0.1),
    }


def init_core(key: jax.Array, config: PolicyConfig) -> Params:
    """A fresh ``{"embedding", "trunk"}``."""
    k_emb, *k_layers = jax.random.split(key, config.trunk_depth + 1)
    # [in, hidden, ..., hidden, body_width]: the last layer is the head's input
    sizes = [config.trunk_input] + [config.hidden] * (config.trunk_depth - 1) + [config.body_width]
    trunk = [_dense(k, a, b) for k, a, b in zip(k_layers, sizes[:-1], sizes[1:], strict=True)]
    embedding = jax.random.normal(k_emb, (config.embedding_dim,), jnp.float32)
    return {"embedding": embedding, "trunk": trunk}


def init_params(key: jax.Array, config: PolicyConfig) -> Params:
    """A whole actor; the body and core halves come from independent keys."""
    k_body, k_core = jax.random.split(key)
    return combine(init_body(k_body, config), init_core(k_core, config))


def combine(body: Params, core: Params) -> Params:
    """The actor made of ``body``'s encoder and head and ``core``'s trunk and embedding."""
    return {
        "encoder": body["encoder"],
        "embedding": core["embedding"],
        "trunk": core["trunk"],
        "head": body["head"],
    }


def is_conditioned(params: Params, task_frame: int = 0) -> bool:
    """Whether the trunk expects the morphology features (read from its input width,
    beside ``task_frame`` task-frame columns)."""
    hidden = params["encoder"]["w"].shape[-1]
    width = hidden + params["embedding"].shape[-1] + task_frame + N_FEATURES
    return bool(params["trunk"][0]["w"].shape[-2] == width)


def apply(params: Params, body: Mapping[str, jax.Array], obs: jax.Array) -> jax.Array:
    """Actions ``(B, ACT_PAD)`` for padded ``obs (B, OBS_PAD)``, before clipping to [-1, 1].

    ``body`` holds the ``Layout.arrays()`` of the body and ``features
    (N_FEATURES,)``, which only a conditioned trunk reads.
    """
    x = (obs - body["shift"]) * body["scale"]
    h = jax.nn.silu(x @ params["encoder"]["w"] + params["encoder"]["b"])
    emb = params["embedding"]
    parts = [h, jnp.broadcast_to(emb, (h.shape[0], emb.shape[-1]))]
    frame_width = body["frame"].shape[-1]
    if frame_width:
        parts.append(obs @ body["frame"])
    if is_conditioned(params, frame_width):
        parts.append(jnp.broadcast_to(body["features"], (h.shape[0], N_FEATURES)))
    z = jnp.concatenate(parts, axis=-1)
    for layer in params["trunk"]:
        z = jax.nn.silu(z @ layer["w"] + layer["b"])
    return obs @ body["skip"] + jnp.tanh(z @ params["head"]["w"] + params["head"]["b"])


@jax.jit
def act(params: Params, body: Mapping[str, jax.Array], obs: jax.Array) -> jax.Array:
    """``apply`` clipped to [-1, 1]: one compilation per (batch, variant) serves every body."""
    return jnp.clip(apply(params, body, obs), -1.0, 1.0)


def _stacked_loss(
    params: Params, bodies: dict[str, jax.Array], obs: jax.Array, act_: jax.Array
) -> jax.Array:
    """Mean over bodies of each body's masked MSE; the body axis ``K`` leads every array."""

    def one(encoder: Params, head: Params, body: dict[str, jax.Array], o: jax.Array, a: jax.Array):
        p = {**params, "encoder": encoder, "head": head}
        err = (apply(p, body, o) - a) ** 2 * body["mask"]
        return jnp.sum(err) / (o.shape[0] * jnp.sum(body["mask"]))

    return jnp.mean(jax.vmap(one)(params["encoder"], params["head"], bodies, obs, act_))


@functools.partial(jax.jit, static_argnames=("frozen", "steps", "batch_size"))
def _fit(
    params: Params,
    bodies: dict[str, jax.Array],
    obs: jax.Array,
    act_: jax.Array,
    key: jax.Array,
    learning_rate: jax.Array,
    *,
    frozen: frozenset[str],
    steps: int,
    batch_size: int,
) -> tuple[Params, jax.Array]:
    n_bodies, n = obs.shape[0], obs.shape[1]
    labels = {part: "frozen" if part in frozen else "train" for part in params}
    adam = optax.adam(optax.cosine_decay_schedule(learning_rate, steps))
    optimiser = optax.multi_transform({"train": adam, "frozen": optax.set_to_zero()}, labels)
    fixed = {part: params[part] for part in params if part in frozen}
    zeros = jax.tree.map(jnp.zeros_like, fixed)

    def step(carry: tuple[Params, Any], k: jax.Array) -> tuple[tuple[Params, Any], jax.Array]:
        train, opt_state = carry
        if batch_size >= n:
            o, a = obs, act_
        else:
            idx = jax.random.randint(k, (n_bodies, batch_size), 0, n)[..., None]
            o, a = jnp.take_along_axis(obs, idx, axis=1), jnp.take_along_axis(act_, idx, axis=1)
        loss, grads = jax.value_and_grad(lambda tr: _stacked_loss({**tr, **fixed}, bodies, o, a))(
            train
        )
        updates, opt_state = optimiser.update({**grads, **zeros}, opt_state, {**train, **fixed})
        train = optax.apply_updates(train, {part: updates[part] for part in train})
        return (train, opt_state), loss

    trainable = {part: params[part] for part in params if part not in frozen}
    init = (trainable, optimiser.init(params))
    (trainable, _), losses = jax.lax.scan(step, init, jax.random.split(key, steps))
    # Frozen parts never enter the update: they come back as the input arrays.
    return {**trainable, **fixed}, losses


def behaviour_clone_stacked(
    params: Params,
    datasets: Sequence[Dataset],
    key: jax.Array,
    train: TrainConfig,
    *,
    frozen: frozenset[str] = frozenset(),
    features: Any = None,
) -> tuple[Params, np.ndarray]:
    """Fit ``K = len(datasets)`` bodies at once; returns the params and the loss per step.

    ``params["encoder"]`` and ``params["head"]`` carry a leading ``K`` axis
    (``stack_bodies``); trunk and embedding are shared. ``features
    (K, N_FEATURES)``, or None for zeros, feeds a conditioned trunk. Each step
    draws ``batch_size`` samples per body and averages the bodies' losses.
    """
    unknown = set(frozen) - set(PARTS)
    if unknown:
        raise ValueError(f"frozen: unknown parts {sorted(unknown)}; parts are {PARTS}")
    if not datasets:
        raise ValueError("datasets: need at least one body")
    sizes = sorted({d.size for d in datasets})
    if len(sizes) != 1:
        raise ValueError(f"datasets: every body needs the same number of samples, got {sizes}")
    k = len(datasets)
    feats = np.zeros((k, N_FEATURES), np.float32) if features is None else np.asarray(features)
    if feats.shape != (k, N_FEATURES):
        raise ValueError(f"features: expected shape ({k}, {N_FEATURES}), got {feats.shape}")
    bodies = {
        name: jnp.asarray(np.stack([d.layout.arrays()[name] for d in datasets]))
        for name in ("mask", "skip", "shift", "scale", "frame")
    }
    bodies["features"] = jnp.asarray(feats, jnp.float32)
    out, losses = _fit(
        params,
        bodies,
        jnp.asarray(np.stack([d.obs for d in datasets])),
        jnp.asarray(np.stack([d.act for d in datasets])),
        key,
        jnp.float32(train.learning_rate),
        frozen=frozenset(frozen),
        steps=train.steps,
        batch_size=train.batch_size,
    )
    return out, np.asarray(losses)


def behaviour_clone(
    params: Params,
    data: Dataset,
    key: jax.Array,
    train: TrainConfig,
    *,
    frozen: frozenset[str] = frozenset(),
    features: Any = None,
) -> tuple[Params, np.ndarray]:
    """Fit one body's actor to ``data``; returns the params and the loss per step ``(steps,)``.

    Parts in ``frozen`` (``CORE`` for transfer) get zero updates and are
    returned as given. ``features (N_FEATURES,)`` feeds a conditioned trunk.
    """
    stacked = {**params, **stack_bodies([params])}
    feats = None if features is None else np.asarray(features)[None]
    out, losses = behaviour_clone_stacked(
        stacked, [data], key, train, frozen=frozen, features=feats
    )
    return unstack_body(out, 0), losses


def stack_bodies(bodies: Sequence[Params]) -> Params:
    """``{"encoder", "head"}`` of several bodies stacked on a leading axis."""
    return {
        part: jax.tree.map(lambda *x: jnp.stack(x), *[b[part] for b in bodies])
        for part in ("encoder", "head")
    }


def unstack_body(params: Params, k: int) -> Params:
    """Body ``k``'s actor out of stacked multi-body params."""
    return {
        **params,
        "encoder": jax.tree.map(lambda x: x[k], params["encoder"]),
        "head": jax.tree.map(lambda x: x[k], params["head"]),
    }


def policy_fn(params: Params, layout: Layout, features: Any = None) -> Callable[[Any], np.ndarray]:
    """``obs (B, obs_dim) -> actions (B, act_dim)`` in numpy, for a backend controller."""
    feats = jnp.zeros(N_FEATURES, jnp.float32) if features is None else jnp.asarray(features)
    body = {name: jnp.asarray(x) for name, x in layout.arrays().items()}
    body["features"] = feats.astype(jnp.float32)

    def fn(obs: Any) -> np.ndarray:
        out = act(params, body, jnp.asarray(pad_observations(obs)))
        return np.asarray(out)[:, : layout.act_dim].astype(np.float64)

    return fn
