"""MuJoCo C against MJX on one task's short rollout: the runner and the comparison that
the backend parity tests share (`tests/producers/embodiment/test_*_parity.py`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from producers.embodiment.sim import backend_mujoco

#: Largest allowed gap on every qpos, observation and distance.
TOLERANCE = 1e-3
#: Control steps of the compared rollout (contacts make longer ones diverge).
STEPS = 10


def run_both(task: Any, goals: np.ndarray, controller: Any) -> tuple[Any, Any]:
    """`STEPS` control steps of `controller` on both backends: (MuJoCo C, MJX), MJX in
    float64 (``jax_enable_x64``, restored after) so that the gap measures the two solvers,
    not float32."""
    import jax

    from producers.embodiment.sim.backend_mjx import MjxRunner

    reference = backend_mujoco.run(task, goals, controller, horizon=STEPS)
    previous = jax.config.jax_enable_x64
    jax.config.update("jax_enable_x64", True)
    try:
        mjx = MjxRunner(task).run(goals, controller, horizon=STEPS)
    finally:
        jax.config.update("jax_enable_x64", previous)
    return reference, mjx


def assert_same(reference: Any, mjx: Any) -> None:
    """qpos, observations and distances agree within `TOLERANCE` (the qpos gap printed)."""
    gap = np.abs(mjx.qpos - reference.qpos).max()
    print(f"max |qpos MJX - MuJoCo C| over {STEPS} control steps: {gap:.2e}")
    for field in ("qpos", "observations", "distances"):
        np.testing.assert_allclose(
            getattr(mjx, field), getattr(reference, field), atol=TOLERANCE, rtol=0, err_msg=field
        )
