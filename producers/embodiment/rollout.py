"""What a backend hands a controller, and what an episode batch returns."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import Any, Protocol

import numpy as np

from producers.embodiment.task import Array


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


@dataclass(frozen=True)
class ObservationPolicy:
    """A controller that sees only observations: ``fn(obs (B, d)) -> (B, nu)``.

    Under the MJX backend ``fn`` must be traceable by JAX.
    """

    fn: Callable[[Array], Array]

    def __call__(self, obs: Array, state: SimState, xp: ModuleType) -> Array:
        return self.fn(obs)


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
