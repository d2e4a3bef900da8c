"""What a backend needs of a task, hands a controller, and returns for an episode batch.

A backend knows no task module: it runs any object with the ``Task`` protocol's
attributes and methods (the reach task's ``ReachTask`` and the locomotion task's
``LocomotionTask`` are two), so a further task needs no change here.

A model may have a floating base, so ``nq`` (qpos columns) and ``nv`` (qvel columns)
can differ: the backends log ``qpos`` with ``nq`` columns. Success is decided from the
final effector-goal distance and whether the episode ever ``fell`` (a state the task
names with ``fallen``; a reach never falls).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING, Any, Generic, Protocol, TypeVar

import numpy as np

if TYPE_CHECKING:
    import mujoco

    from producers.embodiment.sim.robots import Robot

Array = Any  # numpy.ndarray or jax.Array
C = TypeVar("C", bound=type)

#: Controller classes the MJX backend makes JAX pytrees (class -> data fields, meta
#: fields), filled by ``pytree_controller`` where each class is defined.
PYTREE_CONTROLLERS: dict[type, tuple[tuple[str, ...], tuple[str, ...]]] = {}


def pytree_controller(
    *, data_fields: tuple[str, ...], meta_fields: tuple[str, ...]
) -> Callable[[C], C]:
    """Class decorator: the MJX backend registers the class as a pytree dataclass (so one
    compiled rollout serves every instance); the CPU path never imports JAX for it."""

    def record(cls: C) -> C:
        PYTREE_CONTROLLERS[cls] = (data_fields, meta_fields)
        return cls

    return record


class TaskBody(Protocol):
    """What the backends read of a task's body: its start pose and effector point."""

    @property
    def home_qpos(self) -> np.ndarray: ...  # (nq,) the pose an episode starts in
    @property
    def effector_site(self) -> int: ...  # the site whose position is the effector


class Task(Protocol):
    """What both backends read of a task: its model, rates, sizes and array functions.

    The array functions take ``xp`` (``numpy`` or ``jax.numpy``), so the MuJoCo and MJX
    backends run the very same arithmetic.
    """

    @property
    def body(self) -> TaskBody: ...  # the model's home pose and effector site
    @property
    def model(self) -> mujoco.MjModel: ...
    @property
    def n_substeps(self) -> int: ...  # physics steps per control step
    @property
    def horizon(self) -> int: ...  # control steps of an episode
    @property
    def obs_dim(self) -> int: ...
    @property
    def action_dim(self) -> int: ...
    @property
    def home_ctrl(self) -> np.ndarray: ...  # (nu,) the ctrl that holds the home pose

    def observe(
        self,
        qpos: Array,
        qvel: Array,
        effector: Array,
        goal: Array,
        xp: ModuleType = np,
        *,
        t: Any = 0,
    ) -> Array: ...  # (B, obs_dim); t: the control step (a gait clock reads it)

    def action_to_ctrl(self, action: Array, xp: ModuleType = np) -> Array: ...  # (B, nu)

    def distance(
        self, effector: Array, goal: Array, xp: ModuleType = np
    ) -> Array: ...  # (B,) what success measures: effector-goal distance

    def fallen(self, qpos: Array, xp: ModuleType = np) -> Array: ...  # (..., nq) -> (...) bool

    def is_success(self, final_distance: Array, fell: Array) -> Array: ...  # (B,) bool


class _Body(Protocol):
    """What ``TaskBase`` reads of a task's body."""

    @property
    def robot(self) -> Robot: ...
    @property
    def model(self) -> mujoco.MjModel: ...
    @property
    def nu(self) -> int: ...


class _Config(Protocol):
    """What ``TaskBase`` reads of a task's constants."""

    @property
    def horizon(self) -> int: ...  # control steps per episode


BodyT = TypeVar("BodyT", bound=_Body)
ConfigT = TypeVar("ConfigT", bound=_Config)


@dataclass(frozen=True, eq=False)
class TaskBase(Generic[BodyT, ConfigT]):
    """What every task of this producer writes the same way: its body, its constants, its
    physics steps per control step, and the ``Task`` members that follow from them.

    A task subclasses it and adds the rest of ``Task``: ``obs_dim``, ``home_ctrl``,
    ``observation`` (what ``observe`` returns), ``action_to_ctrl``, ``fallen`` and
    ``is_success``, and ``distance`` where success is not the effector-goal distance."""

    body: BodyT
    config: ConfigT
    n_substeps: int  # physics steps per control step

    @property
    def robot(self) -> Robot:
        return self.body.robot

    @property
    def model(self) -> mujoco.MjModel:
        return self.body.model

    @property
    def action_dim(self) -> int:
        return self.body.nu

    @property
    def control_dt(self) -> float:
        return self.n_substeps * float(self.model.opt.timestep)

    @property
    def horizon(self) -> int:
        return self.config.horizon

    def observation(
        self, qpos: Array, qvel: Array, effector: Array, goal: Array, t: Any, xp: ModuleType
    ) -> Array:
        """``(B, obs_dim)`` from ``qpos (B, nq)``, ``qvel (B, nv)``, the effector and goal
        ``(B, 3)``, at control step ``t``: the task's own."""
        raise NotImplementedError

    def observe(
        self,
        qpos: Array,
        qvel: Array,
        effector: Array,
        goal: Array,
        xp: ModuleType = np,
        *,
        t: Any = 0,
    ) -> Array:
        return self.observation(qpos, qvel, effector, goal, t, xp)

    def distance(self, effector: Array, goal: Array, xp: ModuleType = np) -> Array:
        """``(B,)`` what success measures: the effector-goal distance unless the task
        says otherwise."""
        return effector_distance(effector, goal, xp)


def control_substeps(name: str, control_hz: float, model: mujoco.MjModel) -> int:
    """``n_substeps``: the physics steps of ``model`` in one control period of
    ``control_hz``; raises ValueError unless it is a whole number (``name``: the body)."""
    ratio = 1.0 / (control_hz * float(model.opt.timestep))
    n_substeps = int(round(ratio))
    if n_substeps < 1 or abs(ratio - n_substeps) > 1e-6:
        raise ValueError(
            f"control_hz: {control_hz} Hz is not a whole number of "
            f"{model.opt.timestep} s timesteps for {name!r}"
        )
    return n_substeps


def effector_distance(effector: Array, goal: Array, xp: ModuleType = np) -> Array:
    """Euclidean distance ``(B,)`` between ``effector`` and ``goal`` ``(B, 3)``."""
    return xp.sqrt(xp.sum((effector - goal) ** 2, axis=-1))


def outcome(task: Task, qpos: np.ndarray, distances: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(success, fell)``, each ``(B,)`` bool, of logged ``qpos (B, T + 1, nq)`` and
    ``distances (B, T + 1)``: both backends decide an episode by this one function."""
    fell = np.asarray(np.asarray(task.fallen(qpos, np), dtype=bool).any(axis=1))
    return np.asarray(task.is_success(distances[:, -1], fell), dtype=bool), fell


@dataclass(frozen=True)
class SimState:
    """The batch's state at a control step; every array has a leading ``B``."""

    t: Any  # control step index (an int, or a traced scalar under JAX)
    qpos: Array  # (B, nq)
    qvel: Array  # (B, nv)
    effector: Array  # (B, 3)
    goal: Array  # (B, 3)


class Controller(Protocol):
    """Maps a batch of observations (and, for the expert, the state) to actions."""

    def __call__(self, obs: Array, state: SimState, xp: ModuleType) -> Array: ...


@pytree_controller(data_fields=(), meta_fields=("fn",))
@dataclass(frozen=True)
class ObservationPolicy:
    """A controller that sees only observations: ``fn(obs (B, d)) -> (B, nu)``.

    Under the MJX backend ``fn`` must be traceable by JAX.
    """

    fn: Callable[[Array], Array]

    def __call__(self, obs: Array, state: SimState, xp: ModuleType) -> Array:
        return self.fn(obs)


@pytree_controller(data_fields=("actions",), meta_fields=())
@dataclass(frozen=True, eq=False)
class Replay:
    """Open-loop actions ``(B, T, nu)``, replayed step by step."""

    actions: np.ndarray

    def __call__(self, obs: Array, state: SimState, xp: ModuleType) -> Array:
        return xp.take(xp.asarray(self.actions), state.t, axis=1)


@dataclass(frozen=True)
class Rollout:
    """A batch of ``B`` episodes of ``T`` control steps (numpy arrays).

    ``observations[:, t]`` is what the controller saw before sending
    ``actions[:, t]``; ``distances[:, t]`` is the effector-goal distance at that
    moment and ``distances[:, T]`` the final one; ``qpos[:, t]`` likewise;
    ``fell[b]`` whether episode ``b`` was in a fallen state at any logged step.
    """

    goals: np.ndarray  # (B, 3)
    observations: np.ndarray  # (B, T, obs_dim)
    actions: np.ndarray  # (B, T, nu)
    qpos: np.ndarray  # (B, T + 1, nq)
    distances: np.ndarray  # (B, T + 1)
    success: np.ndarray  # (B,) bool
    fell: np.ndarray  # (B,) bool

    @property
    def final_distance(self) -> np.ndarray:
        return self.distances[:, -1]

    @property
    def n_episodes(self) -> int:
        return int(self.goals.shape[0])

    @property
    def horizon(self) -> int:
        return int(self.actions.shape[1])
