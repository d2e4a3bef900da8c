"""MuJoCo C backend (the CPU default): a batch of ``MjData`` stepped in lockstep.

Each control step asks the controller once for the whole batch (so a policy
network runs batched), then advances every episode ``n_substeps`` physics
steps in a single ``mj_step(..., nstep=n_substeps)`` call, which keeps the
per-physics-step Python overhead at zero.
"""

from __future__ import annotations

import mujoco
import numpy as np

from producers.embodiment.sim.rollout import (
    Controller,
    Rollout,
    SimState,
    Task,
    outcome,
)


class MujocoBatch:
    """``B`` episodes of one task, reset to home and stepped together."""

    def __init__(self, task: Task, goals: np.ndarray) -> None:
        goals = np.asarray(goals, dtype=float)
        if goals.ndim != 2 or goals.shape[1] != 3:
            raise ValueError(f"goals: expected shape (B, 3), got {goals.shape}")
        self.task = task
        self.goals = goals
        self.datas = [mujoco.MjData(task.model) for _ in range(len(goals))]
        home_ctrl = task.home_ctrl
        for d in self.datas:
            d.qpos[:] = task.body.home_qpos
            d.ctrl[:] = home_ctrl
        self.t = 0

    def state(self) -> SimState:
        """Positions, velocities and effector of every episode."""
        m, site = self.task.model, self.task.body.effector_site
        b = len(self.datas)
        qpos, qvel = np.empty((b, m.nq)), np.empty((b, m.nv))
        effector = np.empty((b, 3))
        for i, d in enumerate(self.datas):
            # mj_step leaves site_xpos at the pre-integration pose: recompute.
            mujoco.mj_kinematics(m, d)
            qpos[i], qvel[i], effector[i] = d.qpos, d.qvel, d.site_xpos[site]
        return SimState(self.t, qpos, qvel, effector, self.goals)

    def step(self, actions: np.ndarray) -> None:
        """Apply normalised ``actions (B, nu)`` for one control step."""
        ctrl = self.task.action_to_ctrl(np.asarray(actions, dtype=float))
        m, nstep = self.task.model, self.task.n_substeps
        for d, c in zip(self.datas, ctrl, strict=True):
            d.ctrl[:] = c
            mujoco.mj_step(m, d, nstep)
        self.t += 1


def run(
    task: Task, goals: np.ndarray, controller: Controller, *, horizon: int | None = None
) -> Rollout:
    """Run ``B = len(goals)`` episodes of ``horizon`` control steps under ``controller``."""
    steps = task.horizon if horizon is None else horizon
    batch = MujocoBatch(task, goals)
    b = len(batch.goals)
    obs_log = np.empty((b, steps, task.obs_dim))
    act_log = np.empty((b, steps, task.action_dim))
    qpos_log = np.empty((b, steps + 1, task.model.nq))
    dist_log = np.empty((b, steps + 1))
    for t in range(steps + 1):
        state = batch.state()
        qpos_log[:, t] = state.qpos
        dist_log[:, t] = task.distance(state.effector, state.goal)
        if t == steps:
            break
        obs = task.observe(state.qpos, state.qvel, state.effector, state.goal, t=t)
        actions = np.asarray(controller(obs, state, np), dtype=float)
        obs_log[:, t], act_log[:, t] = obs, actions
        batch.step(actions)
    success, fell = outcome(task, qpos_log, dist_log)
    return Rollout(
        goals=batch.goals,
        observations=obs_log,
        actions=act_log,
        qpos=qpos_log,
        distances=dist_log,
        success=success,
        fell=fell,
    )
