"""What a backend needs of a task, hands a controller, and returns for an episode batch.

A backend knows no task module: it runs any object with the ``Task`` protocol's
attributes and methods (the reach task's ``ReachTask`` is one), so a second task
needs no change here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

import numpy as np

if TYPE_CHECKING:
    import mujoco

    from producers.embodiment.sim.task_model import TaskModel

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


class Task(Protocol):
    """What both backends read of a task: its model, rates, sizes and array functions.

    The array functions take ``xp`` (``numpy`` or ``jax.numpy``), so the MuJoCo and MJX
    backends run the very same arithmetic.
    """

    @property
    def body(self) -> TaskModel: ...  # the model, its home pose and effector site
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
        self, qpos: Array, qvel: Array, effector: Array, goal: Array, xp: ModuleType = np
    ) -> Array: ...  # (B, obs_dim)

    def action_to_ctrl(self, action: Array, xp: ModuleType = np) -> Array: ...  # (B, nu)

    def is_success(self, final_distance: Array) -> Array: ...  # (B,) bool


def effector_distance(effector: Array, goal: Array, xp: ModuleType = np) -> Array:
    """Euclidean distance ``(B,)`` between ``effector`` and ``goal`` ``(B, 3)``."""
    return xp.sqrt(xp.sum((effector - goal) ** 2, axis=-1))


@dataclass(frozen=True)
class SimState:
    """The batch's state at a control step; every array has a leading ``B``."""

    t: Any  # control step index (an int, or a traced scalar under JAX)
    qpos: Array  # (B, n)
    qvel: Array  # (B, n)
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
    moment and ``distances[:, T]`` the final one; ``qpos[:, t]`` likewise.
    """

    goals: np.ndarray  # (B, 3)
    observations: np.ndarray  # (B, T, obs_dim)
    actions: np.ndarray  # (B, T, nu)
    qpos: np.ndarray  # (B, T + 1, n)
    distances: np.ndarray  # (B, T + 1)
    success: np.ndarray  # (B,) bool

    @property
    def final_distance(self) -> np.ndarray:
        return self.distances[:, -1]

    @property
    def n_episodes(self) -> int:
        return int(self.goals.shape[0])

    @property
    def horizon(self) -> int:
        return int(self.actions.shape[1])
