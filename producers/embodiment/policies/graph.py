"""A morphology-equivariant message-passing policy over a body's kinematic tree (paper
§4.7), and its behaviour cloning on several bodies at once, in JAX + optax.

Architectural choices, all fixed here:

* **Nodes.** One node per actuated joint of the effector chain (``TaskModel.chain``, in
  chain order), plus one *effector* node, a leaf hung under the deepest chain joint that
  carries the effector. Joints outside the chain (a gripper's fingers) and tendon
  actuators are not nodes: their actuators get the hold action (``home_action``), as the
  expert commands them. Coupled passive joints are not nodes (none of the 13 fixed-base
  arms has one).
* **Edges.** The kinematic tree: a joint's parent is the nearest chain joint above it (an
  earlier joint of the same body, else the deepest chain joint of the nearest ancestor
  body that has one); a root's parent is the welded base. Messages flow parent -> child
  and child -> parent (summed over children) in every round.
* **Descriptors** (``DESCRIPTORS``, 15 numbers, body-independent, at the home pose):
  the joint axis in the parent's frame (3; the parent joint's body frame, or the base
  frame for a root), the anchor's offset from the parent's anchor in that frame divided
  by the chain's ``reach`` (3), half range / pi, range centre / pi, the home position in
  normalised units (3), joint type hinge / slide one-hot (2), log gear (1), the servo's
  natural frequency times the control period ``sqrt(K / I) dt`` and its damping ratio
  ``D / (2 sqrt(K I))`` (2), and an effector flag (1). The effector node has only its
  offset and the flag; everything else is zero.
* **Node state** from the reach observation (its normalisation): a joint's normalised
  position and velocity and its displacement from home in radians / pi (3; zero on the
  effector node). The goal-relative vector and the effector's position relative to the
  base (base frame, divided by ``reach``, 6 numbers) are broadcast to every node.
* **Network** (one weight set for every body): an encoder MLP of ``[descriptor, state,
  broadcast]`` to ``hidden``; ``rounds`` rounds, each with its own three MLPs (shared by
  all nodes and bodies): ``down = f_d([h_parent, h_i])`` where a parent exists, ``up =
  sum over children c of f_u([h_c, h_i])``, and a residual update ``h_i += f_h([h_i,
  down, up])``; a decoder MLP to one number per node. Every MLP is two silu layers of
  ``hidden`` (the decoder's last layer linear, initialised small). Nothing reads a node's
  index, so renumbering the nodes (with the parent indices relabelled) permutes the
  outputs the same way.
* **Sizes** (``GraphConfig``): ``hidden`` 32, 3 rounds, ``N_NODES`` 8 (the longest arm
  chain, 7 joints, plus the effector). A step's cost is about 30k multiply-adds per node
  and sample, so one core runs ~60 steps a second on a 12-arm batch of 32 samples each;
  width 64 cost four times as much. Giving each joint also the sine and cosine of its
  displacement did not lower the loss in a probe, so the state stays three numbers.
* **Output.** ``action_i = position_i + tanh(decoder_i)`` on each actuated node: the same
  position skip as ``frozen_core`` (the observation's normalised joint position is in the
  action's units), so "hold" is ``decoder = 0``; clipped to [-1, 1] when acting.
* **Padding.** Bodies are padded to a node count (``N_NODES`` by default) with a node
  mask; padded nodes have no edges, are zeroed after every round and carry no loss, so
  they change nothing. Observations come padded to ``frozen_core.OBS_PAD`` and each
  node's inputs are gathered by index, so one compiled function trains and runs every
  body, and a training batch mixes 12.
* **Behaviour cloning.** Masked mean squared error to the expert's clean normalised
  actions on the actuated nodes, averaged per body then over bodies; Adam with a
  cosine-decayed step size (peak 1e-2: at the frozen-core's 3e-3 this network underfits
  in the same steps) on per-body minibatches drawn with replacement, under ``jax.jit``
  and ``lax.scan``. Deterministic given the key.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import optax

from producers.embodiment.policies import frozen_core as pol
from producers.embodiment.sim.rollout import ObservationPolicy
from producers.embodiment.sim.task_model import TaskModel
from producers.embodiment.tasks.reach import episodes
from producers.embodiment.tasks.reach.task import ReachTask, make_task

N_NODES = 8  # the longest arm chain (7 joints: panda, kinova_gen3, iiwa, sawyer, fr3) + effector
DESCRIPTORS: tuple[str, ...] = (
    "axis_x", "axis_y", "axis_z",
    "offset_x", "offset_y", "offset_z",
    "half_range", "range_centre", "home",
    "hinge", "slide",
    "log_gear",
    "omega_dt", "damping_ratio",
    "effector",
)  # fmt: skip
N_DESCRIPTORS = len(DESCRIPTORS)
N_STATE = 3  # normalised position, normalised velocity, displacement from home / pi
N_BROADCAST = 6  # goal - effector, effector - base (base frame, / reach)

Params = dict[str, Any]


@dataclass(frozen=True)
class GraphConfig:
    """Network sizes (module docstring)."""

    hidden: int = 32
    rounds: int = 3

    def __post_init__(self) -> None:
        for name in ("hidden", "rounds"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: must be at least 1, got {getattr(self, name)}")


@dataclass(frozen=True, eq=False)
class BodyGraph:
    """One body's kinematic tree, padded to ``n_nodes``; fixed by the body, never trained.

    Arrays, each with leading axis ``n_nodes``: ``parent`` (int, -1 for a root or a
    padded node), ``node_mask`` (1 on real nodes), ``actuated`` (1 on joint nodes),
    ``actuator`` (the actuator id a joint node drives, 0 elsewhere), ``pos_index`` /
    ``vel_index`` (where the node's position / velocity sit in the observation, 0
    elsewhere), ``descriptors (n_nodes, N_DESCRIPTORS)``. ``broadcast_index (6,)`` points
    at the goal-relative and effector vectors. ``home_action (nu,)`` is what the
    non-node actuators get.
    """

    robot: str
    n_real: int
    nu: int
    parent: np.ndarray
    node_mask: np.ndarray
    actuated: np.ndarray
    actuator: np.ndarray
    pos_index: np.ndarray
    vel_index: np.ndarray
    descriptors: np.ndarray
    broadcast_index: np.ndarray
    home_action: np.ndarray

    @property
    def n_nodes(self) -> int:
        return int(self.parent.shape[0])

    def arrays(self) -> dict[str, np.ndarray]:
        """What ``apply`` reads (``actuator`` and ``home_action`` stay outside)."""
        return {
            "parent": self.parent,
            "node_mask": self.node_mask,
            "actuated": self.actuated,
            "pos_index": self.pos_index,
            "vel_index": self.vel_index,
            "descriptors": self.descriptors,
            "broadcast_index": self.broadcast_index,
        }


def _home_data(body: TaskModel) -> mujoco.MjData:
    data = mujoco.MjData(body.model)
    data.qpos[:] = body.home_qpos
    mujoco.mj_kinematics(body.model, data)
    return data


def _parent_joint(model: mujoco.MjModel, body_id: int, joints: Sequence[int], below: int) -> int:
    """The deepest of ``joints`` at or above ``body_id`` (in that body only those ``< below``)."""
    b = body_id
    while b > 0:
        here = [j for j in joints if model.jnt_bodyid[j] == b and j < below]
        if here:
            return max(here)
        b, below = int(model.body_parentid[b]), model.njnt
    return -1


def body_graph(task: ReachTask, n_nodes: int = N_NODES) -> BodyGraph:
    """The padded kinematic tree of ``task``'s body (module docstring)."""
    body, model = task.body, task.model
    chain_act = [int(body.joint_actuators[c]) for c in body.chain]
    joints = [int(body.actuator_joint[c]) for c in body.chain]
    n_real = len(joints) + 1
    if n_real > n_nodes:
        raise ValueError(f"n_nodes: {task.robot.name} needs {n_real} nodes, got {n_nodes}")
    data = _home_data(body)
    n = body.n
    parent = np.full(n_nodes, -1, np.int32)
    desc = np.zeros((n_nodes, N_DESCRIPTORS), np.float32)
    node_of = {j: i for i, j in enumerate(joints)}

    def frame(node: int) -> tuple[np.ndarray, np.ndarray]:
        if node < 0:
            return body.base_pos, body.base_rot
        j = joints[node]
        return data.xanchor[j], data.xmat[model.jnt_bodyid[j]].reshape(3, 3)

    for i, j in enumerate(joints):
        p = _parent_joint(model, int(model.jnt_bodyid[j]), joints, j)
        parent[i] = node_of[p] if p >= 0 else -1
        origin, rot = frame(int(parent[i]))
        k = chain_act[i]
        low, high = body.joint_low[j], body.joint_high[j]
        half, mid = 0.5 * (high - low), 0.5 * (high + low)
        hinge = model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        c = int(body.chain[i])
        stiff, damp, inertia = body.stiffness[c], body.damping[c], body.inertia[c]
        desc[i, 0:3] = data.xaxis[j] @ rot
        desc[i, 3:6] = (data.xanchor[j] - origin) @ rot / body.reach
        desc[i, 6:9] = [half / np.pi, mid / np.pi, (body.home_qpos[j] - mid) / half]
        desc[i, 9:11] = [float(hinge), float(not hinge)]
        desc[i, 11] = np.log(abs(float(model.actuator_gear[k, 0])))
        desc[i, 12] = np.sqrt(stiff / inertia) * task.control_dt
        desc[i, 13] = damp / (2.0 * np.sqrt(stiff * inertia))
    eff = len(joints)
    p = _parent_joint(model, int(model.site_bodyid[body.effector_site]), joints, model.njnt)
    parent[eff] = node_of[p] if p >= 0 else -1
    origin, rot = frame(int(parent[eff]))
    desc[eff, 3:6] = (data.site_xpos[body.effector_site] - origin) @ rot / body.reach
    desc[eff, 14] = 1.0

    def padded(values: Sequence[float], dtype: Any) -> np.ndarray:
        out = np.zeros(n_nodes, dtype)
        out[: len(values)] = values
        return out

    graph = BodyGraph(
        robot=task.robot.name,
        n_real=n_real,
        nu=body.nu,
        parent=parent,
        node_mask=padded([1.0] * n_real, np.float32),
        actuated=padded([1.0] * len(joints), np.float32),
        actuator=padded(chain_act, np.int32),
        pos_index=padded(joints, np.int32),
        vel_index=padded([n + j for j in joints], np.int32),
        descriptors=desc,
        broadcast_index=np.arange(2 * n, 2 * n + N_BROADCAST, dtype=np.int32),
        home_action=np.asarray(body.home_action, np.float32),
    )
    for x in graph.arrays().values():
        x.setflags(write=False)
    return graph


@functools.cache
def graph_of(robot: str, n_nodes: int = N_NODES) -> BodyGraph:
    """``body_graph`` of ``robot``'s reach task, once per process."""
    return body_graph(make_task(robot), n_nodes)


# --- the network ---------------------------------------------------------------------


def _mlp(key: jax.Array, sizes: Sequence[int], last_scale: float = 1.0) -> list[Params]:
    keys = jax.random.split(key, len(sizes) - 1)
    layers = []
    for i, (k, a, b) in enumerate(zip(keys, sizes[:-1], sizes[1:], strict=True)):
        scale = last_scale if i == len(sizes) - 2 else 1.0
        w = jax.random.normal(k, (a, b), jnp.float32) * (scale / np.sqrt(a))
        layers.append({"w": w, "b": jnp.zeros((b,), jnp.float32)})
    return layers


def _run_mlp(layers: list[Params], x: jax.Array, *, linear_last: bool = False) -> jax.Array:
    for i, layer in enumerate(layers):
        x = x @ layer["w"] + layer["b"]
        if not (linear_last and i == len(layers) - 1):
            x = jax.nn.silu(x)
    return x


def init_params(key: jax.Array, config: GraphConfig = GraphConfig()) -> Params:  # noqa: B008
    """Fresh weights: ``{"encoder", "rounds": [{"down", "up", "update"}, ...], "decoder"}``."""
    h = config.hidden
    k_enc, k_dec, *k_rounds = jax.random.split(key, config.rounds + 2)
    rounds = []
    for k in k_rounds:
        kd, ku, kh = jax.random.split(k, 3)
        rounds.append(
            {
                "down": _mlp(kd, [2 * h, h, h]),
                "up": _mlp(ku, [2 * h, h, h]),
                "update": _mlp(kh, [3 * h, h, h]),
            }
        )
    return {
        "encoder": _mlp(k_enc, [N_DESCRIPTORS + N_STATE + N_BROADCAST, h, h]),
        "rounds": rounds,
        # A small last layer starts the policy near "hold the chain where it is".
        "decoder": _mlp(k_dec, [h, h, 1], last_scale=0.1),
    }


def apply(params: Params, graph: dict[str, jax.Array], obs: jax.Array) -> jax.Array:
    """Per-node actions ``(B, n_nodes)`` for padded ``obs (B, OBS_PAD)``, before clipping;
    zero on nodes that drive no actuator. ``graph`` holds ``BodyGraph.arrays()``."""
    mask = graph["node_mask"][:, None]  # (N, 1)
    parent = graph["parent"]
    has_parent = (parent >= 0).astype(jnp.float32)[:, None]
    parent_idx = jnp.maximum(parent, 0)
    # children[c, p] = 1 where p is c's parent: sums the children's messages into p.
    children = (parent[:, None] == jnp.arange(parent.shape[0])[None, :]).astype(jnp.float32)
    pos = obs[:, graph["pos_index"]] * graph["actuated"]  # (B, N)
    vel = obs[:, graph["vel_index"]] * graph["actuated"]
    half, home = graph["descriptors"][:, 6] * jnp.pi, graph["descriptors"][:, 8]
    disp = (pos - home * graph["actuated"]) * half / jnp.pi
    state = jnp.stack([pos, vel, disp], axis=-1)  # (B, N, 3)
    broadcast = obs[:, graph["broadcast_index"]]  # (B, 6)
    b, n = obs.shape[0], parent.shape[0]
    x = jnp.concatenate(
        [
            jnp.broadcast_to(graph["descriptors"], (b, n, N_DESCRIPTORS)),
            state,
            jnp.broadcast_to(broadcast[:, None, :], (b, n, N_BROADCAST)),
        ],
        axis=-1,
    )
    h = _run_mlp(params["encoder"], x) * mask
    for layer in params["rounds"]:
        h_parent = jnp.take(h, parent_idx, axis=1)
        down = _run_mlp(layer["down"], jnp.concatenate([h_parent, h], -1)) * has_parent
        to_parent = _run_mlp(layer["up"], jnp.concatenate([h, h_parent], -1)) * has_parent
        up = jnp.einsum("cp,bch->bph", children, to_parent)
        h = (h + _run_mlp(layer["update"], jnp.concatenate([h, down, up], -1))) * mask
    out = _run_mlp(params["decoder"], h, linear_last=True)[..., 0]
    return (pos + jnp.tanh(out)) * graph["actuated"]


@jax.jit
def act(params: Params, graph: dict[str, jax.Array], obs: jax.Array) -> jax.Array:
    """``apply`` clipped to [-1, 1]: one compilation per (batch, node count) serves every body."""
    return jnp.clip(apply(params, graph, obs), -1.0, 1.0)


def node_labels(graph: BodyGraph, actions: Any) -> np.ndarray:
    """Expert actions ``(S, nu or ACT_PAD)`` gathered onto the nodes: ``(S, n_nodes)``."""
    actions = np.asarray(actions, np.float32)
    return actions[:, graph.actuator] * graph.actuated


def full_action(graph: BodyGraph, node_actions: Any) -> np.ndarray:
    """``(B, nu)`` actions: each chain actuator from its node, the rest ``home_action``."""
    node_actions = np.asarray(node_actions)
    out = np.repeat(graph.home_action[None].astype(np.float64), len(node_actions), axis=0)
    k = graph.n_real - 1  # joint nodes come first; the effector node drives nothing
    out[:, graph.actuator[:k]] = node_actions[:, :k]
    return out


def policy_fn(params: Params, graph: BodyGraph) -> Callable[[Any], np.ndarray]:
    """``obs (B, obs_dim) -> actions (B, nu)`` in numpy, for a backend controller."""
    arrays = {name: jnp.asarray(x) for name, x in graph.arrays().items()}

    def fn(obs: Any) -> np.ndarray:
        return full_action(graph, act(params, arrays, jnp.asarray(pol.pad_observations(obs))))

    return fn


def evaluate(params: Params, robot: str, goals: np.ndarray) -> float:
    """Closed-loop success rate on ``robot``'s reach task over ``goals (n_eval, 3)``: all
    episodes as one MuJoCo batch, the policy called once per control step."""
    task = make_task(robot)
    rollout = episodes.run_controller(
        task, goals, ObservationPolicy(policy_fn(params, graph_of(robot)))
    )
    return float(np.mean(rollout.success))


# --- behaviour cloning ---------------------------------------------------------------


@dataclass(frozen=True)
class TrainConfig:
    """Adam steps on ``batch_per_body`` samples of each body per step."""

    steps: int = 2000
    batch_per_body: int = 32
    learning_rate: float = 1e-2  # peak; cosine-decayed to 0 over ``steps``

    def __post_init__(self) -> None:
        for name in ("steps", "batch_per_body"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: must be at least 1, got {getattr(self, name)}")
        if not self.learning_rate > 0:
            raise ValueError(f"learning_rate: must be positive, got {self.learning_rate}")


def _loss(
    params: Params, graphs: dict[str, jax.Array], obs: jax.Array, lab: jax.Array
) -> jax.Array:
    """Mean over bodies (leading axis ``K``) of each body's masked MSE on actuated nodes."""

    def one(graph: dict[str, jax.Array], o: jax.Array, a: jax.Array) -> jax.Array:
        w = graph["actuated"]
        err = (apply(params, graph, o) - a) ** 2 * w
        return jnp.sum(err) / (o.shape[0] * jnp.sum(w))

    return jnp.mean(jax.vmap(one)(graphs, obs, lab))


def loss(
    params: Params, graphs: Sequence[BodyGraph], obs: Sequence[Any], labels: Sequence[Any]
) -> float:
    """The training loss on whole datasets: ``obs[k] (S, OBS_PAD)`` and ``labels[k] (S,
    n_nodes)`` (``node_labels``) of body ``k``, equal ``S`` for every body."""
    stacked = _stack(graphs)
    return float(_loss(params, stacked, jnp.asarray(np.stack(obs)), jnp.asarray(np.stack(labels))))


@functools.partial(jax.jit, static_argnames=("steps", "batch"))
def _fit(
    params: Params,
    graphs: dict[str, jax.Array],
    obs: jax.Array,
    lab: jax.Array,
    key: jax.Array,
    learning_rate: jax.Array,
    *,
    steps: int,
    batch: int,
) -> tuple[Params, jax.Array]:
    n_bodies, n = obs.shape[0], obs.shape[1]
    adam = optax.adam(optax.cosine_decay_schedule(learning_rate, steps))

    def step(carry: tuple[Params, Any], k: jax.Array) -> tuple[tuple[Params, Any], jax.Array]:
        p, opt_state = carry
        idx = jax.random.randint(k, (n_bodies, batch), 0, n)
        o = jnp.take_along_axis(obs, idx[..., None], axis=1)
        a = jnp.take_along_axis(lab, idx[..., None], axis=1)
        value, grads = jax.value_and_grad(_loss)(p, graphs, o, a)
        updates, opt_state = adam.update(grads, opt_state, p)
        return (optax.apply_updates(p, updates), opt_state), value

    (params, _), losses = jax.lax.scan(
        step, (params, adam.init(params)), jax.random.split(key, steps)
    )
    return params, losses


def _stack(graphs: Sequence[BodyGraph]) -> dict[str, jax.Array]:
    sizes = sorted({g.n_nodes for g in graphs})
    if len(sizes) != 1:
        raise ValueError(f"graphs: every body needs the same node count, got {sizes}")
    return {
        name: jnp.asarray(np.stack([g.arrays()[name] for g in graphs]))
        for name in graphs[0].arrays()
    }


def behaviour_clone(
    params: Params,
    graphs: Sequence[BodyGraph],
    datasets: Sequence[pol.Dataset],
    key: jax.Array,
    train: TrainConfig,
) -> tuple[Params, np.ndarray]:
    """Fit one weight set to ``K`` bodies at once; returns the params and the loss per step.

    ``datasets[k]`` (padded observations, expert actions) belongs to ``graphs[k]``; every
    body needs the same sample count. Each step draws ``batch_per_body`` samples per body.
    """
    if not graphs or len(graphs) != len(datasets):
        raise ValueError(
            f"graphs, datasets: need one dataset per body, got {len(graphs)}, {len(datasets)}"
        )
    sizes = sorted({d.size for d in datasets})
    if len(sizes) != 1:
        raise ValueError(f"datasets: every body needs the same number of samples, got {sizes}")
    obs = jnp.asarray(np.stack([d.obs for d in datasets]))
    lab = jnp.asarray(
        np.stack([node_labels(g, d.act) for g, d in zip(graphs, datasets, strict=True)])
    )
    out, losses = _fit(
        params,
        _stack(graphs),
        obs,
        lab,
        key,
        jnp.float32(train.learning_rate),
        steps=train.steps,
        batch=train.batch_per_body,
    )
    return out, np.asarray(losses)
