"""Benchmark: the embodiment producer's simulation against a raw ``mj_step`` loop.

For one body of each class, a 50-episode evaluation (the expert's tracking
controller, 40 control steps per episode) on the MuJoCo C backend, beside a
plain Python loop of ``mujoco.mj_step(model, data)`` on the same task model
for the same number of physics steps, in the same run. The ratio is the
backend's physics steps per second over the raw loop's (goal: >= 0.5). IK
planning happens once per goal before the episodes and is timed apart.

Where JAX sees a GPU, the MJX backend's env-steps/s at a batch of 4,096
episodes is printed too (compilation excluded: one warm-up run first);
otherwise it says that part is skipped.

The locomotion task (``tasks.locomotion``, the four quadrupeds, contacts on): a
``LOCO_EPISODES``-episode run of the trot expert (400 control steps of 10 physics
steps) on the MuJoCo C backend beside the same raw loop on the same model for the
same number of physics steps, and at a batch of 4,096 under MJX where there is a GPU.

The arm task (``tasks.arm``, reach with gravity on, the arms' class task): for each of
its control arms, a 50-episode run of its expert on the MuJoCo C backend beside a raw
loop replaying the expert's own ctrl (the same moving, gravity-loaded physics) for the
same number of physics steps, as a ratio; and the per-item cost of one control item at
the control's budget is in data/README.md (phase logs), not here. The humanoid task
(``tasks.humanoid``, stand and reach on the floor) is measured the same way on its
control's three bodies.

Run: MENAGERIE_ROOT=../shared/menagerie python3 benchmarks/producer.py [--task reach|locomotion|arm|humanoid|all]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from producers.embodiment.sim import backend_mujoco
from producers.embodiment.tasks.arm import expert as arm_expert
from producers.embodiment.tasks.arm import task as arm
from producers.embodiment.tasks.locomotion import expert as loco_expert
from producers.embodiment.tasks.locomotion import task as loco
from producers.embodiment.tasks.reach.expert import plan
from producers.embodiment.tasks.reach.task import make_task, sample_goals

BODIES = ("ur5e", "go2", "unitree_h1")  # an arm, a quadruped, a humanoid
N_EPISODES, MJX_BATCH, REPEATS, SEED = 50, 4096, 3, 0
LOCO_EPISODES = 16


def raw_loop_seconds(
    model: mujoco.MjModel, home: np.ndarray, ctrl: np.ndarray, steps: int
) -> float:
    data = mujoco.MjData(model)
    data.qpos[:] = home
    data.ctrl[:] = ctrl
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return time.perf_counter() - start


def cpu_row(robot: str) -> str:
    task = make_task(robot)
    goals = sample_goals(task, np.random.default_rng(SEED), N_EPISODES)
    start = time.perf_counter()
    expert = plan(task, goals)
    planning = time.perf_counter() - start
    env_steps = N_EPISODES * task.config.horizon
    physics_steps = env_steps * task.n_substeps
    backend, raw = [], []
    for _ in range(REPEATS):  # interleaved, best of REPEATS each: a shared machine is noisy
        start = time.perf_counter()
        backend_mujoco.run(task, goals, expert)
        backend.append(time.perf_counter() - start)
        raw.append(raw_loop_seconds(task.model, task.body.home_qpos, task.home_ctrl, physics_steps))
    b, r = min(backend), min(raw)
    return (
        f"| {robot} | {task.robot.robot_class} | {task.n_substeps} | {env_steps / b:,.0f} | "
        f"{physics_steps / b:,.0f} | {physics_steps / r:,.0f} | {r / b:.2f} | {planning:.2f} |"
    )


def mjx_rows() -> list[str]:
    try:
        import jax
    except ImportError:
        return ["MJX: skipped (JAX is not installed)."]
    device = jax.devices()[0]
    if device.platform != "gpu":
        return [
            f"MJX: skipped, no GPU (JAX's default device is {device.platform}: {device.device_kind})."
        ]
    from producers.embodiment.sim.backend_mjx import MjxRunner

    rows = [
        f"MJX on {device.device_kind}, batch {MJX_BATCH}:",
        "",
        "| body | env-steps/s | physics steps/s |",
        "|---|---|---|",
    ]
    for robot in BODIES:
        task = make_task(robot)
        goals = sample_goals(task, np.random.default_rng(SEED), MJX_BATCH)
        expert = plan(task, goals)
        runner = MjxRunner(task)
        runner.run(goals, expert)  # compile
        start = time.perf_counter()
        runner.run(goals, expert)
        seconds = time.perf_counter() - start
        env_steps = MJX_BATCH * task.config.horizon
        rows.append(
            f"| {robot} | {env_steps / seconds:,.0f} | {env_steps * task.n_substeps / seconds:,.0f} |"
        )
    return rows


def replay_seconds(task, ctrl: np.ndarray) -> float:
    """A raw loop of ``mj_step`` replaying ``ctrl (B, T, nu)``, one call per physics step."""
    model, start = task.model, time.perf_counter()
    for episode in ctrl:
        data = mujoco.MjData(model)
        data.qpos[:] = task.body.home_qpos
        for c in episode:
            data.ctrl[:] = c
            for _ in range(task.n_substeps):
                mujoco.mj_step(model, data)
    return time.perf_counter() - start


def locomotion_cpu_row(robot: str) -> str:
    """The backend vs two raw loops: standing still at the home ctrl (as for reach), and
    replaying the expert's own ctrl (the same walking physics, contacts changing)."""
    task = loco.make_task(robot)
    goals = loco.sample_goals(task, np.random.default_rng(SEED), LOCO_EPISODES)
    expert = loco_expert.plan(task, goals)
    env_steps = LOCO_EPISODES * task.horizon
    physics_steps = env_steps * task.n_substeps
    backend, raw, replay = [], [], []
    for _ in range(REPEATS):
        start = time.perf_counter()
        rollout = backend_mujoco.run(task, goals, expert)
        backend.append(time.perf_counter() - start)
        raw.append(raw_loop_seconds(task.model, task.body.home_qpos, task.home_ctrl, physics_steps))
        ctrl = task.action_to_ctrl(rollout.actions.reshape(-1, task.action_dim))
        replay.append(replay_seconds(task, ctrl.reshape(rollout.actions.shape)))
    b, r, w = min(backend), min(raw), min(replay)
    return (
        f"| {robot} | {task.n_substeps} | {env_steps / b:,.0f} | {physics_steps / b:,.0f} | "
        f"{physics_steps / r:,.0f} | {r / b:.2f} | {physics_steps / w:,.0f} | {w / b:.2f} |"
    )


def locomotion_mjx_rows() -> list[str]:
    try:
        import jax
    except ImportError:
        return ["MJX locomotion: skipped (JAX is not installed)."]
    device = jax.devices()[0]
    if device.platform != "gpu":
        return [
            f"MJX locomotion: skipped, no GPU (JAX's default device is {device.platform}: "
            f"{device.device_kind})."
        ]
    from producers.embodiment.sim.backend_mjx import MjxRunner

    rows = [
        f"MJX locomotion on {device.device_kind}, batch {MJX_BATCH}:",
        "",
        "| body | env-steps/s | physics steps/s |",
        "|---|---|---|",
    ]
    for robot in loco.QUADRUPEDS:
        task = loco.make_task(robot)
        goals = loco.sample_goals(task, np.random.default_rng(SEED), MJX_BATCH)
        expert = loco_expert.plan(task, goals)
        runner = MjxRunner(task)
        runner.run(goals, expert)  # compile
        start = time.perf_counter()
        runner.run(goals, expert)
        seconds = time.perf_counter() - start
        env_steps = MJX_BATCH * task.horizon
        rows.append(
            f"| {robot} | {env_steps / seconds:,.0f} | {env_steps * task.n_substeps / seconds:,.0f} |"
        )
    return rows


def reach_main() -> None:
    print(
        f"MuJoCo {mujoco.__version__}; {N_EPISODES}-episode evaluation vs a raw mj_step loop, best of {REPEATS}\n"
    )
    print(
        "| body | class | physics steps / env step | env-steps/s | physics steps/s | raw mj_step/s | ratio | IK plan s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for robot in BODIES:
        print(cpu_row(robot), flush=True)
    print()
    print("\n".join(mjx_rows()))


def locomotion_main() -> None:
    print(
        f"Locomotion: {LOCO_EPISODES}-episode trot expert run vs a raw mj_step loop, "
        f"best of {REPEATS}\n"
    )
    print(
        "| body | physics steps / env step | env-steps/s | physics steps/s "
        "| raw mj_step/s, standing | ratio | raw mj_step/s, replaying the walk | ratio |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for robot in loco.QUADRUPEDS:
        print(locomotion_cpu_row(robot), flush=True)
    print()
    print("\n".join(locomotion_mjx_rows()))


ARM_BODIES = ("ur5e", "ur10e", "panda")  # the same-body control's arms
HUMANOID_BODIES = ("g1", "robotis_op3", "fourier_n1")  # the humanoid same-body control's


def arm_cpu_row(robot: str, family: str = "arm") -> str:
    """The backend vs a raw loop replaying the expert's ctrl on the class task's model
    (the arm task's gravity-on arm, or the humanoid task's body standing on the floor)."""
    if family == "humanoid":
        from producers.embodiment.tasks.humanoid import expert as hum_expert
        from producers.embodiment.tasks.humanoid import task as hum

        task, draw, plan_of = hum.make_task(robot), hum.sample_goals, hum_expert.plan
    else:
        task, draw, plan_of = arm.make_task(robot), sample_goals, arm_expert.plan
    goals = draw(task, np.random.default_rng(SEED), N_EPISODES)
    start = time.perf_counter()
    expert = plan_of(task, goals)
    planning = time.perf_counter() - start
    env_steps = N_EPISODES * task.horizon
    physics_steps = env_steps * task.n_substeps
    backend, replay = [], []
    for _ in range(REPEATS):
        start = time.perf_counter()
        rollout = backend_mujoco.run(task, goals, expert)
        backend.append(time.perf_counter() - start)
        ctrl = task.action_to_ctrl(rollout.actions.reshape(-1, task.action_dim))
        replay.append(replay_seconds(task, ctrl.reshape(rollout.actions.shape)))
    b, w = min(backend), min(replay)
    return (
        f"| {robot} | {task.n_substeps} | {env_steps / b:,.0f} | {physics_steps / b:,.0f} | "
        f"{physics_steps / w:,.0f} | {w / b:.2f} | {planning:.2f} |"
    )


def arm_main() -> None:
    print(
        f"Arm task (gravity on): {N_EPISODES}-episode expert run vs a raw mj_step loop "
        f"replaying its ctrl, best of {REPEATS}\n"
    )
    print(
        "| body | physics steps / env step | env-steps/s | physics steps/s "
        "| raw mj_step/s, replaying | ratio | IK + gravity-lead plan s |"
    )
    print("|---|---|---|---|---|---|---|")
    for robot in ARM_BODIES:
        print(arm_cpu_row(robot), flush=True)


def humanoid_main() -> None:
    print(
        f"Humanoid task (stand and reach, floor and contacts on): {N_EPISODES}-episode expert "
        f"run vs a raw mj_step loop replaying its ctrl, best of {REPEATS}\n"
    )
    print(
        "| body | physics steps / env step | env-steps/s | physics steps/s "
        "| raw mj_step/s, replaying | ratio | IK + stance plan s |"
    )
    print("|---|---|---|---|---|---|---|")
    for robot in HUMANOID_BODIES:
        print(arm_cpu_row(robot, "humanoid"), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description="The producer's simulation vs raw mj_step.")
    parser.add_argument(
        "--task", choices=("reach", "locomotion", "arm", "humanoid", "all"), default="all"
    )
    args = parser.parse_args()
    if args.task in ("reach", "all"):
        reach_main()
        print()
    if args.task in ("locomotion", "all"):
        locomotion_main()
        print()
    if args.task in ("arm", "all"):
        arm_main()
        print()
    if args.task in ("humanoid", "all"):
        humanoid_main()


if __name__ == "__main__":
    main()
