"""MJX backend (for GPUs): episodes under ``jax.vmap``, time under ``jax.lax.scan``.

The task arithmetic (observation, action to ctrl, success) and the
controllers are the very functions the MuJoCo backend runs, called with
``xp = jax.numpy``. JAX and MJX are imported only when a runner is made, so
the CPU path never needs them. MJX computes in float32 unless the caller
enables ``jax_enable_x64``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from producers.embodiment.sim.rollout import (
    PYTREE_CONTROLLERS,
    Controller,
    Rollout,
    SimState,
    Task,
    outcome,
)

_REGISTERED: set[type] = set()


def _register_controllers() -> None:
    """Make the controllers of ``PYTREE_CONTROLLERS`` pytrees (each once, whenever its
    module was imported), so one compiled rollout serves many plans."""
    import jax

    for cls, (data_fields, meta_fields) in list(PYTREE_CONTROLLERS.items()):
        if cls not in _REGISTERED:
            jax.tree_util.register_dataclass(
                cls, data_fields=list(data_fields), meta_fields=list(meta_fields)
            )
            _REGISTERED.add(cls)


class MjxRunner:
    """Runs batches of one task's episodes on the default JAX device."""

    def __init__(self, task: Task) -> None:
        import jax
        from mujoco import mjx

        _register_controllers()
        self.task = task
        self.model = mjx.put_model(task.model)
        self.device = jax.devices()[0]
        self._compiled: dict[Any, Any] = {}

    def run(
        self, goals: np.ndarray, controller: Controller, *, horizon: int | None = None
    ) -> Rollout:
        """Like ``backend_mujoco.run``: ``B = len(goals)`` episodes under ``controller``."""
        import jax

        _register_controllers()
        goals = np.asarray(goals, dtype=float)
        if goals.ndim != 2 or goals.shape[1] != 3:
            raise ValueError(f"goals: expected shape (B, 3), got {goals.shape}")
        steps = self.task.horizon if horizon is None else horizon
        treedef = jax.tree_util.tree_structure(controller)
        key = (steps, treedef)
        if key not in self._compiled:
            self._compiled[key] = jax.jit(self._rollout_fn(steps))
        obs, act, qpos, dist = jax.device_get(self._compiled[key](goals, controller))
        dist, qpos = np.asarray(dist, dtype=float), np.asarray(qpos, dtype=float)
        success, fell = outcome(self.task, qpos, dist)
        return Rollout(
            goals=goals.astype(float),
            observations=np.asarray(obs, dtype=float),
            actions=np.asarray(act, dtype=float),
            qpos=qpos,
            distances=dist,
            success=success,
            fell=fell,
        )

    def _rollout_fn(self, steps: int):
        import jax
        import jax.numpy as jnp
        from mujoco import mjx

        task, mx = self.task, self.model
        site, n_sub = task.body.effector_site, task.n_substeps
        home = jnp.asarray(task.body.home_qpos)
        home_ctrl = jnp.asarray(task.home_ctrl)

        def effector(d):
            return mjx.kinematics(mx, d).site_xpos[site]

        def physics(d, ctrl):
            def substep(d, _):
                return mjx.step(mx, d), None

            d, _ = jax.lax.scan(substep, d.replace(ctrl=ctrl), None, length=n_sub)
            return d

        def rollout(goals, controller):
            def fresh(_):
                return mjx.make_data(mx).replace(qpos=home, ctrl=home_ctrl)

            data = jax.vmap(fresh)(jnp.arange(goals.shape[0]))

            def control_step(d, t):
                eff = jax.vmap(effector)(d)
                obs = task.observe(d.qpos, d.qvel, eff, goals, jnp, t=t)
                act = controller(obs, SimState(t, d.qpos, d.qvel, eff, goals), jnp)
                dist = task.distance(eff, goals, jnp)
                d_next = jax.vmap(physics)(d, task.action_to_ctrl(act, jnp))
                return d_next, (obs, act, d.qpos, dist)

            last, (obs, act, qpos, dist) = jax.lax.scan(control_step, data, jnp.arange(steps))
            final = task.distance(jax.vmap(effector)(last), goals, jnp)
            # scan stacks time first; Rollout wants (B, T, ...).
            return (
                jnp.swapaxes(obs, 0, 1),
                jnp.swapaxes(act, 0, 1),
                jnp.concatenate([jnp.swapaxes(qpos, 0, 1), last.qpos[:, None]], axis=1),
                jnp.concatenate([dist.T, final[:, None]], axis=1),
            )

        return rollout
