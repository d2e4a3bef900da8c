"""Source training, frozen-core transfer, scratch, multi-source pretraining, evaluation.

* ``train_source(robot, seed, budget)``: every part of a fresh actor is cloned
  from ``budget.n_source`` expert demonstrations of the source body.
* ``transfer(source, target, seed)``: the source's trunk and embedding are
  frozen into an actor with a fresh target encoder and head, which are cloned
  from ``n_adapt`` target demonstrations.
* ``scratch(target, seed)``: the same architecture from random init, every part
  trained on the *same* demonstrations, with the same fresh encoder/head init
  and the same minibatch sequence as ``transfer``: the pair differs only in
  the core.
* ``pretrain_conditioned(sources, seed, ...)``: the conditioned core of the
  leave-one-out experiment, one encoder/head per source and one shared core.
* ``evaluate(params, target, goals)``: closed-loop success over a batch of
  episodes on the MuJoCo C backend, one jitted policy call per control step.

The experiments that combine these arms into rows are in ``experiments/``.

Every draw is keyed by ``(purpose, body, seed)`` through ``purpose_seed``, never by
the other body of a pair: the target's adaptation demonstrations, its
evaluation goals and its fresh encoder/head are the same for all 28 sources,
and scratch is computed once per (target, seed, budget) per process.

Every arm takes ``task`` (a ``tasks.family`` name, default ``"reach"``): the same
policy code trains and evaluates on the reach task of every experiment so far and on
the quadrupeds' locomotion task (paper §4.5); only the task differs. A non-reach
family's draws are keyed by its own purposes (``TaskFamily.purpose``), so the reach
rows are exactly what they were.
"""

from __future__ import annotations

import dataclasses
import functools
import time
import zlib
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, fields
from types import ModuleType
from typing import Any

import jax
import numpy as np

from producers.base import report_phase
from producers.embodiment.policies import frozen_core as pol
from producers.embodiment.sim.robots import get_robot
from producers.embodiment.sim.rollout import Controller, ObservationPolicy, SimState
from producers.embodiment.tasks.family import family

Params = pol.Params


@dataclass(frozen=True)
class Budget:
    """Data and optimisation sizes of one campaign (docs/policy.md gives the reasons)."""

    n_source: int = 200  # source demonstrations (pairwise)
    n_adapt: int = 30  # target demonstrations for transfer and scratch (paper: 30)
    n_eval: int = 50  # evaluation episodes (paper: 50)
    hidden: int = 128
    embedding_dim: int = 16
    trunk_depth: int = 2
    batch_size: int = 256  # samples per body per Adam step
    learning_rate: float = 3e-3  # peak, cosine-decayed to 0
    source_steps: int = 3000
    adapt_steps: int = 1000  # transfer fine-tune and scratch alike
    loo_demos_per_body: int = 30  # each of the other bodies in LOO pretraining
    loo_steps: int = 3000
    loo_batch_per_body: int = 32
    demo_noise: float = 0.1  # std of the DART perturbation, normalised action units
    # The policy's body/core interface width (docs/policy.md); 0: the task family's own
    # (``TaskFamily.interface``). Left out of ``to_dict`` at 0, so budgets that never set
    # it keep the protocols they had.
    interface: int = 0
    # Independent restarts of the adaptation per item (docs/policy.md, "Restarts"): each
    # restart draws its own adaptation demonstrations, fresh encoder/head, minibatches and
    # scratch core under the same source; an item's successes are the restarts' means.
    # Left out of ``to_dict`` at 1, so budgets that never set it keep their protocols.
    restarts: int = 1
    # The task frame the trunk reads (docs/policy.md, quadrupeds "Fourth round"): W > 0
    # makes the observation's last W columns the frame, in place of the task family's own
    # (``TaskFamily.task_frame``); 0: the family's. Left out of ``to_dict`` at 0.
    task_frame: int = 0
    # The encoder's code width alone (``PolicyConfig.encoder_width``); 0: the interface's.
    # Left out of ``to_dict`` at 0.
    encoder_width: int = 0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _NON_NEGATIVE and not value >= 0:
                raise ValueError(f"{f.name}: must be non-negative, got {value}")
            if f.name not in _NON_NEGATIVE and not value > 0:
                raise ValueError(f"{f.name}: must be positive, got {value}")

    def policy(self, *, conditioned: bool = False, task_frame: int = 0) -> pol.PolicyConfig:
        return pol.PolicyConfig(
            self.hidden, self.embedding_dim, self.trunk_depth, conditioned, task_frame
        )

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        for name in ("interface", "task_frame", "encoder_width"):
            if not out[name]:
                del out[name]
        if self.restarts == 1:
            del out["restarts"]
        return out

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], base: Budget | None = None) -> Budget:
        """``base`` (default: ``FULL``) with ``values`` replacing its fields."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"budget: unknown fields {unknown}; fields are {sorted(known)}")
        return cls(**{**asdict(base or FULL), **values})


_NON_NEGATIVE = ("demo_noise", "interface", "task_frame", "encoder_width")

FULL = Budget()
SMOKE = Budget(
    n_source=20,
    n_adapt=10,
    n_eval=10,
    hidden=64,
    source_steps=300,
    adapt_steps=100,
    loo_demos_per_body=10,
    loo_steps=300,
    loo_batch_per_body=64,
)
BUDGETS: dict[str, Budget] = {"full": FULL, "smoke": SMOKE}

# --- timing (per process, for the benchmark; never part of a result) -----------------

_TIMES: dict[str, float] = {}
_COMPILE_EVENTS = (
    "/jax/core/compile/jaxpr_trace_duration",
    "/jax/core/compile/jaxpr_to_mlir_module_duration",
    "/jax/core/compile/backend_compile_duration",
)


@contextmanager
def timed_phase(name: str) -> Iterator[None]:
    """Add the wall time of the block to phase ``name``'s total (`phase_times`), and tell
    the runner's progress bar the item is in it (`report_phase`)."""
    report_phase(name)
    start = time.perf_counter()
    try:
        yield
    finally:
        _TIMES[name] = _TIMES.get(name, 0.0) + time.perf_counter() - start


def _on_jax_event(event: str, duration_secs: float, **_: str | int) -> None:
    if event in _COMPILE_EVENTS:
        _TIMES["jit_compile"] = _TIMES.get("jit_compile", 0.0) + duration_secs


jax.monitoring.register_event_duration_secs_listener(_on_jax_event)


def phase_times() -> dict[str, float]:
    """Seconds spent in this process per phase: ``demos``, ``source``, ``transfer``,
    ``scratch``, ``evaluate``, ``loo_pretrain`` (exclusive of each other) and
    ``jit_compile`` (tracing + compiling, already inside the phase that triggered it)."""
    return dict(_TIMES)


def clear_caches() -> None:
    """Forget every cached dataset, policy and score of this process (for tests)."""
    for cached in (
        demonstrations,
        evaluation_goals,
        train_source,
        scratch,
        scratch_success,
    ):
        cached.cache_clear()


# --- seeds, bodies, data -------------------------------------------------------------


def purpose_seed(purpose: str, robot: str, seed: int) -> int:
    """A 32-bit seed for one purpose, body and replicate (stable across processes)."""
    words = [int(seed), zlib.crc32(purpose.encode()), zlib.crc32(robot.encode())]
    return int(np.random.SeedSequence(words).generate_state(1)[0])


def purpose_key(purpose: str, robot: str, seed: int) -> jax.Array:
    """The JAX key of `purpose_seed`."""
    return jax.random.key(purpose_seed(purpose, robot, seed))


def restart_purpose(purpose: str, restart: int) -> str:
    """The seed purpose of ``purpose`` in adaptation restart ``restart``: restart 0 is the
    purpose itself, so a one-restart item draws exactly what it always drew."""
    if not isinstance(restart, int) or isinstance(restart, bool) or restart < 0:
        raise ValueError(f"restart: must be a non-negative integer, got {restart!r}")
    return purpose if restart == 0 else f"{purpose}#restart{restart}"


def check_seed(seed: int) -> None:
    if not isinstance(seed, int | np.integer) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed: must be a non-negative integer, got {seed!r}")


LAYOUT_EPISODES = 20  # expert episodes whose statistics standardise a body's observations
LAYOUT_SEED = 0
LAYOUT_STD_FLOOR = 0.1


def task_frame_columns(env: Any, task: str, frame: int = 0) -> tuple[int, int] | None:
    """The observation columns a ``task`` policy's trunk reads as its task frame: the last
    ``frame`` columns if ``frame`` > 0 (``Budget.task_frame``), else the family's own."""
    if not frame:
        return family(task).task_frame(env)
    dim = int(env.obs_dim)
    if frame > dim:
        raise ValueError(f"budget.task_frame: {frame} columns, but the observation has {dim}")
    return dim - frame, dim


@functools.cache
def layout_of(robot: str, task: str = "reach", frame: int = 0) -> pol.Layout:
    """The body's padded layout, a property of the body (and the policy's task frame,
    ``task_frame_columns``) alone.

    Each effector-chain actuator skips from its joint's position; observations
    are standardised by the mean and standard deviation (floored) of
    ``LAYOUT_EPISODES`` expert episodes drawn with a fixed seed, so every arm of
    every experiment on this body sees the same encoder input.
    """
    fam = family(task)
    env = fam.make_task(robot)
    pairs = fam.skip_pairs(env)
    with timed_phase("demos"):
        rng = np.random.default_rng(purpose_seed(fam.purpose("layout"), robot, LAYOUT_SEED))
        goals = fam.sample_goals(env, rng, LAYOUT_EPISODES)
        ref = fam.run(env, goals, fam.plan(env, goals))
    obs = ref.observations.reshape(-1, env.obs_dim)
    scale = 1.0 / np.maximum(obs.std(axis=0), LAYOUT_STD_FLOOR)
    columns = task_frame_columns(env, task, frame)
    if columns is not None:
        # The task frame goes to the trunk alone: the encoder sees the body's own state,
        # so the goal can enter the policy only through the core (docs/policy.md).
        scale[columns[0] : columns[1]] = 0.0
    return pol.make_layout(env.obs_dim, env.action_dim, pairs, obs.mean(axis=0), scale, columns)


def policy_config(budget: Budget, task: str, *, conditioned: bool = False) -> pol.PolicyConfig:
    """The network of a ``task`` policy: the budget's sizes, the task's frame and interface
    (or the budget's, where it sets them), the budget's encoder width."""
    config = budget.policy(conditioned=conditioned, task_frame=frame_width(task, budget.task_frame))
    return dataclasses.replace(
        config,
        interface=budget.interface or family(task).interface,
        encoder_width=budget.encoder_width,
    )


def frame_width(task: str, frame: int = 0) -> int:
    """How many task-frame columns the trunk of a ``task`` policy reads (0: none); ``frame``
    > 0 is a budget's own (``Budget.task_frame``)."""
    fam = family(task)
    columns = task_frame_columns(fam.make_task(fam.reference_body), task, frame)
    return 0 if columns is None else columns[1] - columns[0]


@dataclass(eq=False)
class _Perturbed:
    """The expert executed with Gaussian noise on its chain actuators; records its clean actions.

    Behaviour cloning from clean rollouts only sees the expert's own path and
    drifts off it in closed loop; labelling perturbed states with the clean
    expert action (DART, Laskey et al. 2017) shows the policy how to come back.
    """

    expert: Controller
    chain_actuators: np.ndarray
    sigma: float
    rng: np.random.Generator
    clean: list[np.ndarray] = field(default_factory=list)

    def __call__(self, obs: Any, state: SimState, xp: ModuleType) -> np.ndarray:
        action = np.asarray(self.expert(obs, state, xp), dtype=float)
        self.clean.append(action)
        noisy = action.copy()
        cols = self.chain_actuators
        noisy[:, cols] += self.sigma * self.rng.standard_normal((len(action), len(cols)))
        return np.clip(noisy, -1.0, 1.0)


@functools.lru_cache(maxsize=256)
def demonstrations(
    robot: str, seed: int, n: int, role: str, noise: float, task: str = "reach", frame: int = 0
) -> pol.Dataset:
    """``n`` expert episodes of ``robot`` executed with ``noise`` and labelled with the clean
    expert action; ``role`` ("source", "adapt") keys the goals and the noise. A task that
    fixes its own DART noise (``TaskFamily.demo_noise``: locomotion.v2) uses that instead.
    ``frame`` is the policy's task frame (``layout_of``); the episodes do not depend on it."""
    fam = family(task)
    noise = noise if fam.demo_noise is None else fam.demo_noise
    env, layout = fam.make_task(robot), layout_of(robot, task, frame)
    words = purpose_seed(fam.purpose(f"{role}-demos"), robot, seed)
    goal_seq, noise_seq = np.random.SeedSequence(words).spawn(2)
    with timed_phase("demos"):
        goals = fam.sample_goals(env, np.random.default_rng(goal_seq), n)
        shaken = fam.noise_actuators(env)
        expert = fam.plan(env, goals)
        controller = _Perturbed(expert, shaken, noise, np.random.default_rng(noise_seq))
        rollout = fam.run(env, goals, controller)
        labels = np.stack(controller.clean, axis=1)
        return pol.make_dataset(rollout.observations, labels, layout)


@functools.lru_cache(maxsize=256)
def evaluation_goals(target: str, seed: int, n_eval: int, task: str = "reach") -> np.ndarray:
    """``(n_eval, 3)`` goals keyed by ``(target, seed)`` only: the same for every policy."""
    fam = family(task)
    goals = fam.evaluation_goals(
        target, n_eval, purpose_seed(fam.purpose("eval-goals"), target, seed)
    )
    goals.setflags(write=False)
    return goals


def _train(budget: Budget, steps: int, batch_size: int | None = None) -> pol.TrainConfig:
    return pol.TrainConfig(steps, batch_size or budget.batch_size, budget.learning_rate)


def _fresh_target_body(
    target: str, seed: int, budget: Budget, task: str = "reach", restart: int = 0
) -> Params:
    # Shared by transfer, scratch and the LOO few-shot arms (the shapes do not depend on
    # conditioning), so paired arms start from the same encoder and head.
    config = policy_config(budget, task)
    purpose = family(task).purpose(restart_purpose("target-body", restart))
    return pol.init_body(purpose_key(purpose, target, seed), config)


def check_features(features: Any) -> np.ndarray:
    f = np.asarray(features, dtype=np.float32)
    if f.shape != (pol.N_FEATURES,) or not np.all(np.isfinite(f)):
        raise ValueError(f"features: expected {pol.N_FEATURES} finite numbers, got shape {f.shape}")
    return f


# --- the arms ------------------------------------------------------------------------


@functools.lru_cache(maxsize=64)
def train_source(robot: str, seed: int, budget: Budget = FULL, task: str = "reach") -> Params:
    """An actor with every part cloned from ``budget.n_source`` demonstrations of ``robot``."""
    robot = get_robot(robot).name
    check_seed(seed)
    fam = family(task)
    data = demonstrations(
        robot, seed, budget.n_source, "source", budget.demo_noise, task, budget.task_frame
    )
    with timed_phase("source"):
        config = policy_config(budget, task)
        params = pol.init_params(purpose_key(fam.purpose("source-init"), robot, seed), config)
        batches = purpose_key(fam.purpose("source-batches"), robot, seed)
        out, _ = pol.behaviour_clone(params, data, batches, _train(budget, budget.source_steps))
        return jax.block_until_ready(out)


def _adapt(
    phase: str,
    initial: Params,
    target: str,
    seed: int,
    n_adapt: int,
    budget: Budget,
    *,
    frozen: frozenset[str],
    features: Any = None,
    task: str = "reach",
    restart: int = 0,
) -> Params:
    """Clone ``initial`` on the target's adaptation demonstrations (the same for every arm
    of a restart)."""
    role = restart_purpose("adapt", restart)
    data = demonstrations(target, seed, n_adapt, role, budget.demo_noise, task, budget.task_frame)
    with timed_phase(phase):
        out, _ = pol.behaviour_clone(
            initial,
            data,
            purpose_key(
                family(task).purpose(restart_purpose("adapt-batches", restart)), target, seed
            ),
            _train(budget, budget.adapt_steps),
            frozen=frozen,
            features=features,
        )
        return jax.block_until_ready(out)


def transfer(
    source_params: Params,
    target: str,
    seed: int,
    n_adapt: int | None = None,
    *,
    budget: Budget = FULL,
    features: Any = None,
    task: str = "reach",
    restart: int = 0,
) -> Params:
    """The source's trunk + embedding, frozen, under a fresh target encoder + head
    cloned from ``n_adapt`` (default ``budget.n_adapt``) target demonstrations.

    ``features`` (the target's 13-vector) is needed when the core is conditioned.
    ``restart`` > 0 draws the demonstrations, encoder/head and batches anew
    (``restart_purpose``).
    """
    target = get_robot(target).name
    check_seed(seed)
    n = budget.n_adapt if n_adapt is None else n_adapt
    body = _fresh_target_body(target, seed, budget, task, restart)
    initial = pol.combine(body, source_params)
    return _adapt(
        "transfer",
        initial,
        target,
        seed,
        n,
        budget,
        frozen=pol.CORE,
        features=features,
        task=task,
        restart=restart,
    )


@functools.lru_cache(maxsize=64)
def scratch(
    target: str,
    seed: int,
    n_adapt: int | None = None,
    *,
    budget: Budget = FULL,
    features: tuple[float, ...] | None = None,
    task: str = "reach",
    restart: int = 0,
) -> Params:
    """The same architecture from random init, every part cloned from the same demonstrations.

    With ``features`` (the target's 13-vector, a tuple so it can key the cache)
    the architecture is the conditioned one of the LOO experiment. ``restart`` as in
    ``transfer``: the scratch of a restart pairs with the transfers of the same restart.
    """
    target = get_robot(target).name
    check_seed(seed)
    n = budget.n_adapt if n_adapt is None else n_adapt
    config = policy_config(budget, task, conditioned=features is not None)
    purpose = family(task).purpose(restart_purpose("scratch-core", restart))
    core = pol.init_core(purpose_key(purpose, target, seed), config)
    initial = pol.combine(_fresh_target_body(target, seed, budget, task, restart), core)
    return _adapt(
        "scratch",
        initial,
        target,
        seed,
        n,
        budget,
        frozen=frozenset(),
        features=features,
        task=task,
        restart=restart,
    )


def evaluate(
    params: Params,
    target: str,
    goals: np.ndarray,
    *,
    features: Any = None,
    task: str = "reach",
    frame: int = 0,
) -> float:
    """Closed-loop success rate of ``params`` on ``target`` over ``goals (n_eval, 3)``.

    All episodes run as one MuJoCo batch; the policy is called once per control step.
    ``frame``: the task frame ``params`` were trained with (``Budget.task_frame``).
    """
    target = get_robot(target).name
    fam = family(task)
    env, layout = fam.make_task(target), layout_of(target, task, frame)
    with timed_phase("evaluate"):
        fn = pol.policy_fn(params, layout, features)
        rollout = fam.run(env, goals, ObservationPolicy(fn))
        return float(np.mean(rollout.success))


@functools.lru_cache(maxsize=64)
def scratch_success(
    target: str,
    seed: int,
    budget: Budget,
    features: tuple[float, ...] | None,
    task: str = "reach",
    restart: int = 0,
) -> float:
    """The scratch arm's score: one per (target, seed, budget, variant, task, restart) and
    process, on the (target, seed) evaluation goals every restart shares."""
    params = scratch(target, seed, budget=budget, features=features, task=task, restart=restart)
    goals = evaluation_goals(target, seed, budget.n_eval, task)
    return evaluate(params, target, goals, features=features, task=task, frame=budget.task_frame)


def pretrain_conditioned(
    sources: Sequence[str],
    seed: int,
    budget: Budget,
    features: Mapping[str, Any],
    heldout: str,
    demos_per_source: int | None = None,
) -> Params:
    """Conditioned multi-source pretraining: own encoder/head per source, one shared core,
    on ``demos_per_source`` (default ``budget.loo_demos_per_body``) demonstrations each."""
    n = budget.loo_demos_per_body if demos_per_source is None else demos_per_source
    datasets = [demonstrations(s, seed, n, "source", budget.demo_noise) for s in sources]
    config = budget.policy(conditioned=True)
    with timed_phase("loo_pretrain"):
        bodies = [
            pol.init_body(purpose_key("loo-body", f"{heldout}/{s}", seed), config) for s in sources
        ]
        params = {
            **pol.init_core(purpose_key("loo-core", heldout, seed), config),
            **pol.stack_bodies(bodies),
        }
        out, _ = pol.behaviour_clone_stacked(
            params,
            datasets,
            purpose_key("loo-batches", heldout, seed),
            _train(budget, budget.loo_steps, budget.loo_batch_per_body),
            features=np.stack([check_features(features[s]) for s in sources]),
        )
        return jax.block_until_ready(out)
