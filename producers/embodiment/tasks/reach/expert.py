"""The demonstrator: damped least-squares inverse kinematics, then joint tracking.

Planning (``solve_ik``, kinematics only, MuJoCo C). For each goal, iterate from
the home pose, with ``A = J C`` (effector Jacobian times the chain coupling,
joint equalities included) and ``e = goal - effector``:

    dq = A^T (A A^T + (ik_damping * reach)^2 I)^-1 e,    q <- clip(q + dq, range)

where joints at a limit that the step pushes further are frozen (their column
of ``A`` zeroed). Stop once ``|e| < ik_tolerance * tolerance``. Plain
gradient-like IK stalls where a joint limit blocks the way (a quadruped's hip
abduction at its stop); then it restarts from ``ik_restarts`` further
configurations drawn from ``seed``, keeping the best. Goals come from
configurations inside the ranges, so a solution exists.

Acting (``Expert``, the same arithmetic on numpy and jax.numpy): command the
chain's joints along the straight joint-space line to the solution, at most
``max_step`` rad per control step for the joint with the farthest to go, less
a velocity term that damps the body's own servo:

    target = q + min(1, max_step / max|q* - q|) (q* - q) - v qdot

and hold every other actuator at home. A straight line in a box of joint
ranges never leaves it, so tracking cannot meet a limit. Some servos are
built for walking under contact and ring in free space (anymal_c's hips:
damping ratio 0.08). With servo stiffness ``K``, damping ``D`` and moved
inertia ``I`` (all at the joint), ``v = (2 zeta sqrt(K I) - D) / K`` raises
the ratio to ``zeta = target_damping_ratio``; it is clipped to
``[0, damping_cap I / (K T)]`` so that the velocity feedback, sampled every
control period ``T``, stays well inside its stable range.
Everything is deterministic given ``seed``.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import mujoco
import numpy as np

from producers.embodiment.sim.rollout import Array, SimState, pytree_controller
from producers.embodiment.tasks.reach.task import ReachTask, target_to_action


@dataclass(frozen=True)
class ExpertConfig:
    """Constants of the demonstrator (module docstring)."""

    ik_damping: float = 0.05  # DLS damping, as a fraction of the chain's reach
    ik_iterations: int = 100  # per start
    ik_restarts: int = 8  # further starts after home
    ik_tolerance: float = 0.1  # stop when within this fraction of the task tolerance
    max_step: float = 1.0  # largest joint-target lead per control step, rad
    target_damping_ratio: float = 0.7  # servo damping ratio the velocity term aims for
    damping_cap: float = 0.2  # bound on the velocity term, see the module docstring
    seed: int = 0  # draws the restart configurations

    def __post_init__(self) -> None:
        for name in ("ik_damping", "ik_tolerance", "max_step", "damping_cap"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: must be positive, got {getattr(self, name)}")
        if self.ik_iterations < 1:
            raise ValueError(f"ik_iterations: must be at least 1, got {self.ik_iterations}")
        if self.ik_restarts < 0:
            raise ValueError(f"ik_restarts: must be non-negative, got {self.ik_restarts}")
        if self.target_damping_ratio < 0:
            raise ValueError(
                f"target_damping_ratio: must be non-negative, got {self.target_damping_ratio}"
            )


@dataclass(frozen=True)
class IkSolution:
    """Chain configurations for ``B`` goals."""

    q: np.ndarray  # (B, c) chain joint positions, in task.body.chain order
    residual: np.ndarray  # (B,) effector-goal distance at q, metres
    converged: np.ndarray  # (B,) bool, residual below the IK tolerance


def chain_qpos(task: ReachTask, q_chain: np.ndarray) -> np.ndarray:
    """``(nq,)`` the home pose with the effector chain's joints at ``q_chain (c,)`` and the
    joints they drive moved with them (``coupling``), clipped to the joint ranges."""
    b = task.body
    joints = b.actuator_joint[b.chain]
    full = b.home_qpos + b.coupling[:, b.chain] @ (q_chain - b.home_qpos[joints])
    return np.clip(full, b.joint_low, b.joint_high)


def _descend(
    task: ReachTask, data: mujoco.MjData, goal: np.ndarray, q: np.ndarray, config: ExpertConfig
) -> tuple[np.ndarray, float]:
    b, m = task.body, task.model
    joints = b.actuator_joint[b.chain]
    low, high = b.joint_low[joints], b.joint_high[joints]
    coupling = b.coupling[:, b.chain]
    lam2 = (config.ik_damping * b.reach) ** 2
    stop = config.ik_tolerance * task.tolerance_m
    jac = np.empty((3, m.nv))
    best_q, best = q, np.inf
    for _ in range(config.ik_iterations):
        data.qpos[:] = chain_qpos(task, q)
        mujoco.mj_kinematics(m, data)
        mujoco.mj_comPos(m, data)
        err = goal - data.site_xpos[b.effector_site]
        dist = float(np.linalg.norm(err))
        if dist < best:
            best_q, best = q, dist
        if dist < stop:
            break
        mujoco.mj_jacSite(m, data, jac, None, b.effector_site)
        a = jac @ coupling
        push = a.T @ err
        blocked = ((q <= low + 1e-9) & (push < 0)) | ((q >= high - 1e-9) & (push > 0))
        a = a * ~blocked
        q = np.clip(q + a.T @ np.linalg.solve(a @ a.T + lam2 * np.eye(3), err), low, high)
    return best_q, best


def solve_ik(
    task: ReachTask, goals: np.ndarray, config: ExpertConfig = ExpertConfig()
) -> IkSolution:  # noqa: B008
    """DLS IK for ``goals (B, 3)``; see the module docstring."""
    goals = np.asarray(goals, dtype=float)
    if goals.ndim != 2 or goals.shape[1] != 3:
        raise ValueError(f"goals: expected shape (B, 3), got {goals.shape}")
    b = task.body
    joints = b.actuator_joint[b.chain]
    rng = np.random.default_rng(config.seed)
    starts = [b.home_qpos[joints]] + list(
        rng.uniform(
            b.joint_low[joints], b.joint_high[joints], size=(config.ik_restarts, len(joints))
        )
    )
    stop = config.ik_tolerance * task.tolerance_m
    data = mujoco.MjData(task.model)
    q = np.empty((len(goals), len(joints)))
    residual = np.empty(len(goals))
    for g, goal in enumerate(goals):
        residual[g] = np.inf
        for start in starts:
            q_try, dist = _descend(task, data, goal, start.copy(), config)
            if dist < residual[g]:
                q[g], residual[g] = q_try, dist
            if dist < stop:
                break
    return IkSolution(q=q, residual=residual, converged=residual < stop)


@pytree_controller(data_fields=("q_goal", "velocity_gain"), meta_fields=("task", "max_step"))
@dataclass(frozen=True, eq=False)
class Expert:
    """Tracks planned chain configurations: a backend controller.

    ``q_goal (B, c)`` from ``solve_ik``; ``velocity_gain (c,)`` is ``v`` above.
    """

    task: ReachTask
    q_goal: np.ndarray
    velocity_gain: np.ndarray
    max_step: float = 1.0

    def __call__(self, obs: Array, state: SimState, xp: ModuleType) -> Array:
        return tracking_action(
            self.task, state.qpos, state.qvel, self.q_goal, self.velocity_gain, self.max_step, xp
        )


def velocity_gain(task: ReachTask, config: ExpertConfig = ExpertConfig()) -> np.ndarray:  # noqa: B008
    """``(c,)`` the velocity term ``v`` of the tracking law (module docstring)."""
    b = task.body
    k, d, i = b.stiffness[b.chain], b.damping[b.chain], b.inertia[b.chain]
    wanted = (2 * config.target_damping_ratio * np.sqrt(k * i) - d) / k
    return np.clip(wanted, 0.0, config.damping_cap * i / (k * task.control_dt))


def tracking_action(
    task: ReachTask,
    qpos: Array,
    qvel: Array,
    q_goal: Array,
    gain: np.ndarray,
    max_step: float,
    xp: ModuleType = np,
) -> Array:
    """Actions ``(B, nu)`` leading ``qpos, qvel (B, n)`` towards ``q_goal (B, c)``."""
    b = task.body
    joints = b.actuator_joint[b.chain]
    q = qpos[:, joints]
    gap = q_goal - q
    farthest = xp.max(xp.abs(gap), axis=-1, keepdims=True)
    target = (
        q + gap * xp.minimum(1.0, max_step / xp.maximum(farthest, 1e-12)) - gain * qvel[:, joints]
    )
    select = np.zeros((len(b.chain), b.nu))
    select[np.arange(len(b.chain)), b.joint_actuators[b.chain]] = 1.0
    on_chain = select.sum(axis=0)
    return b.home_action * (1.0 - on_chain) + target_to_action(task, target @ select, xp) * on_chain


def plan(task: ReachTask, goals: np.ndarray, config: ExpertConfig = ExpertConfig()) -> Expert:  # noqa: B008
    """The expert for ``goals (B, 3)``: IK solved now, tracking at run time."""
    return Expert(
        task, solve_ik(task, goals, config).q, velocity_gain(task, config), config.max_step
    )
