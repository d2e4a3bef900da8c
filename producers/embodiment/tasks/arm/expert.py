"""The arm task's demonstrator: the reach expert's IK and joint tracking, plus a
gravity lead.

Planning (MuJoCo C, numpy): ``reach.expert.solve_ik`` gives each goal's chain
configuration ``q*``; then, at ``q*`` with zero velocity, the load each chain joint's
servo must carry, ``g = qfrc_bias - qfrc_passive`` (gravity, less joint springs), over
the servo's stiffness ``K`` is the lead ``g / K`` by which the command must exceed the
joint angle for the servo to hold ``q*`` at rest.

Acting (numpy and jax.numpy alike): the reach expert's law with the lead added,

    target = q + min(1, max_step / max|q* - q|) (q* - q) - v qdot + g / K,

every other actuator held at home. Deterministic given ``ExpertConfig.seed``.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import mujoco
import numpy as np

from producers.embodiment.sim.rollout import Array, SimState, pytree_controller
from producers.embodiment.tasks.arm.task import ArmTask
from producers.embodiment.tasks.reach.expert import (
    ExpertConfig,
    chain_qpos,
    solve_ik,
    velocity_gain,
)
from producers.embodiment.tasks.reach.task import target_to_action

__all__ = ["ArmExpert", "ExpertConfig", "gravity_lead", "plan", "tracking_action"]


def gravity_lead(task: ArmTask, q_chain: np.ndarray) -> np.ndarray:
    """``(B, c)`` command lead ``g / K`` that holds each chain configuration ``(B, c)``."""
    b, m = task.body, task.model
    data = mujoco.MjData(m)
    dofs = b.actuator_joint[b.chain]
    lead = np.empty_like(np.asarray(q_chain, dtype=float))
    for i, q in enumerate(q_chain):
        data.qpos[:] = chain_qpos(task, q)
        data.qvel[:] = 0.0
        mujoco.mj_forward(m, data)
        lead[i] = (data.qfrc_bias[dofs] - data.qfrc_passive[dofs]) / b.stiffness[b.chain]
    return lead


@pytree_controller(
    data_fields=("q_goal", "lead", "velocity_gain"), meta_fields=("task", "max_step")
)
@dataclass(frozen=True, eq=False)
class ArmExpert:
    """Tracks planned chain configurations ``q_goal (B, c)`` with the gravity lead
    ``lead (B, c)``; ``velocity_gain (c,)`` is the reach expert's ``v``."""

    task: ArmTask
    q_goal: np.ndarray
    lead: np.ndarray
    velocity_gain: np.ndarray
    max_step: float = 1.0

    def __call__(self, obs: Array, state: SimState, xp: ModuleType) -> Array:
        return tracking_action(
            self.task,
            state.qpos,
            state.qvel,
            self.q_goal,
            self.lead,
            self.velocity_gain,
            self.max_step,
            xp,
        )


def tracking_action(
    task: ArmTask,
    qpos: Array,
    qvel: Array,
    q_goal: Array,
    lead: Array,
    gain: Array,
    max_step: float,
    xp: ModuleType = np,
) -> Array:
    """Actions ``(B, nu)`` leading ``qpos, qvel (B, n)`` towards ``q_goal (B, c)``."""
    b = task.body
    joints = b.actuator_joint[b.chain]
    q = qpos[:, joints]
    gap = q_goal - q
    farthest = xp.max(xp.abs(gap), axis=-1, keepdims=True)
    step = xp.minimum(1.0, max_step / xp.maximum(farthest, 1e-12))
    target = q + gap * step - gain * qvel[:, joints] + lead
    select = np.zeros((len(b.chain), b.nu))
    select[np.arange(len(b.chain)), b.joint_actuators[b.chain]] = 1.0
    on_chain = select.sum(axis=0)
    return b.home_action * (1.0 - on_chain) + target_to_action(task, target @ select, xp) * on_chain


def plan(task: ArmTask, goals: np.ndarray, config: ExpertConfig | None = None) -> ArmExpert:
    """The expert for ``goals (B, 3)``: IK and the gravity lead now, tracking at run time."""
    config = config or ExpertConfig()
    q = solve_ik(task, goals, config).q
    return ArmExpert(task, q, gravity_lead(task, q), velocity_gain(task, config), config.max_step)
