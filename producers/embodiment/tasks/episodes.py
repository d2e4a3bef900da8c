"""Expert runs, demonstrations and evaluations of any task, from what the task defines.

A task package (``reach``, ``locomotion``, or a new one beside them) defines one
`TaskEpisodes`: the four things that differ between tasks. Its ``episodes`` module then
exposes that object's methods as its functions, with the same names and signatures for
every task, so the policy code and the producer switch tasks by module::

    EPISODES = TaskEpisodes(
        make_task,       # (robot name, config | None) -> the body's task
        sample_goals,    # (task, rng, n) -> (n, 3) goals
        plan,            # (task, goals, expert config | None) -> controller
        success_radius,  # task -> metres
        check_robot=one_of("locomotion", QUADRUPEDS),  # optional: the bodies it runs on
    )
    evaluation_goals = EPISODES.evaluation_goals
    run_expert_episodes = EPISODES.run_expert_episodes
    demonstrations = EPISODES.demonstrations
    evaluate_policy = EPISODES.evaluate_policy

A task whose module can be run (``python -m ...episodes --expert``) to print the
expert's success per body gives its ``main`` as ``expert_main`` over its ``EPISODES``.

Plain numpy results, no I/O. Every function is deterministic given ``seed``: goals come
from ``numpy.random.default_rng(seed)`` (the expert's own randomness, if any, is its
config's). The MuJoCo backend is the default; ``backend="mjx"`` runs the same episodes
under MJX (JAX must be installed).
"""

from __future__ import annotations

import argparse
import csv
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Generic, Protocol, TypeVar

import numpy as np

from producers.embodiment.sim.episodes import (
    Backend,
    Demonstrations,
    EpisodeStats,
    check_request,
    demonstrations_of,
    run_controller,
    summarise,
)
from producers.embodiment.sim.robots import Robot, get_robot
from producers.embodiment.sim.rollout import Array, Controller, ObservationPolicy, Rollout, Task


class BodyTask(Task, Protocol):
    """A task of one body: what both backends read (`sim.rollout.Task`) and its robot."""

    @property
    def robot(self) -> Robot: ...


TaskT = TypeVar("TaskT", bound=BodyTask)
ConfigT = TypeVar("ConfigT")
ExpertT = TypeVar("ExpertT")


def known_robot(robot: str) -> None:
    """The default robot check: any body of the registry (`sim.robots.get_robot`)."""
    get_robot(robot)


def one_of(kind: str, bodies: tuple[str, ...]) -> Callable[[str], None]:
    """A robot check for a task of ``bodies`` only (``kind``: what the message calls them)."""

    def check(robot: str) -> None:
        if get_robot(robot).name not in bodies:
            raise ValueError(f"robot: {robot!r} is not one of the {kind} bodies {bodies}")

    return check


@dataclass(frozen=True, eq=False)
class TaskEpisodes(Generic[TaskT, ConfigT, ExpertT]):
    """What differs between tasks' episodes; the methods are the same for every task.

    Attributes:
        make_task: ``(robot name, task config or None) -> task`` (a `BodyTask`).
        sample_goals: ``(task, rng, n) -> (n, 3)`` goals.
        plan: ``(task, (n, 3) goals, expert config or None) -> Controller``: the expert.
        success_radius: ``task -> metres``: an episode succeeds within it of its goal.
        check_robot: raises ValueError for a body the task does not run on (default:
            any body of the registry).
    """

    make_task: Callable[[str, ConfigT | None], TaskT]
    sample_goals: Callable[[TaskT, np.random.Generator, int], np.ndarray]
    plan: Callable[[TaskT, np.ndarray, ExpertT | None], Controller]
    success_radius: Callable[[TaskT], float]
    check_robot: Callable[[str], None] = known_robot

    def _check(self, robot: str, n: int, seed: int, backend: str) -> None:
        self.check_robot(robot)
        check_request(n, seed, backend)

    def _stats(self, task: TaskT, rollout: Rollout, backend: Backend, wall: float) -> EpisodeStats:
        return summarise(task.robot.name, task, rollout, backend, wall, self.success_radius(task))

    def _expert(
        self,
        robot: str,
        n: int,
        seed: int,
        backend: Backend,
        config: ConfigT | None,
        expert_config: ExpertT | None,
    ) -> tuple[TaskT, Rollout]:
        """The expert's batch of ``n`` episodes on goals drawn with ``seed``."""
        self._check(robot, n, seed, backend)
        task = self.make_task(robot, config)
        goals = self.sample_goals(task, np.random.default_rng(seed), n)
        return task, run_controller(task, goals, self.plan(task, goals, expert_config), backend)

    def evaluation_goals(
        self, robot: str, n: int, seed: int, *, config: ConfigT | None = None
    ) -> np.ndarray:
        """``(n, 3)`` goals for ``seed``: the same for every policy evaluated on ``robot``."""
        return self.sample_goals(self.make_task(robot, config), np.random.default_rng(seed), n)

    def run_expert_episodes(
        self,
        robot_name: str,
        n_episodes: int,
        seed: int,
        *,
        backend: Backend = "mujoco",
        config: ConfigT | None = None,
        expert_config: ExpertT | None = None,
    ) -> EpisodeStats:
        """The expert on ``n_episodes`` goals drawn with ``seed``."""
        start = time.perf_counter()
        task, rollout = self._expert(robot_name, n_episodes, seed, backend, config, expert_config)
        return self._stats(task, rollout, backend, time.perf_counter() - start)

    def demonstrations(
        self,
        robot_name: str,
        n: int,
        seed: int,
        *,
        backend: Backend = "mujoco",
        config: ConfigT | None = None,
        expert_config: ExpertT | None = None,
    ) -> Demonstrations:
        """``n`` expert episodes (observation, action) on goals drawn with ``seed``."""
        task, rollout = self._expert(robot_name, n, seed, backend, config, expert_config)
        return demonstrations_of(task.robot.name, rollout)

    def evaluate_policy(
        self,
        robot_name: str,
        policy: Callable[[Array], Array],
        n_episodes: int,
        seed: int,
        *,
        backend: Backend = "mujoco",
        config: ConfigT | None = None,
    ) -> EpisodeStats:
        """A policy ``(B, obs_dim) -> (B, nu)`` on ``evaluation_goals(robot_name,
        n_episodes, seed)``. The whole batch is passed at once; under MJX ``policy`` must
        be traceable."""
        self._check(robot_name, n_episodes, seed, backend)
        start = time.perf_counter()
        task = self.make_task(robot_name, config)
        goals = self.evaluation_goals(robot_name, n_episodes, seed, config=config)
        rollout = run_controller(task, goals, ObservationPolicy(policy), backend)
        return self._stats(task, rollout, backend, time.perf_counter() - start)


def expert_main(
    argv: list[str] | None,
    episodes: TaskEpisodes[Any, Any, Any],
    kind: str,
    bodies: tuple[str, ...],
    *,
    tolerance: bool = False,
    csv_fields: Callable[[], dict[str, object]] | None = None,
) -> int:
    """``python -m producers.embodiment.tasks.<kind>.episodes --expert [--episodes 50]
    [--seed 0] [bodies...]``: the expert's success per body (default ``bodies``), a
    Markdown table on stdout. ``tolerance`` adds the success radius's column;
    ``csv_fields`` adds ``--csv PATH``, which also writes the table there, each row
    with the columns ``csv_fields()`` returns (the task's version and config) before its
    wall seconds."""
    parser = argparse.ArgumentParser(description=f"The {kind} expert's success per body.")
    parser.add_argument("--expert", action="store_true", help="run the expert (the only mode)")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    if csv_fields is not None:
        parser.add_argument("--csv", default=None, help="also write the table to this CSV file")
    parser.add_argument("bodies", nargs="*", default=list(bodies))
    args = parser.parse_args(argv)
    if not args.expert:
        parser.error("nothing to do: pass --expert")
    head = ["body", "episodes", "seed", "success", "fell", "mean final distance (m)"]
    head += ["tolerance (m)"] * tolerance + ["wall (s)"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    rows: list[dict[str, object]] = []
    for robot in args.bodies:
        try:
            s = episodes.run_expert_episodes(robot, args.episodes, args.seed)
        except ValueError as error:
            parser.error(str(error))
        cells = [robot, s.n_episodes, args.seed, f"{s.success_rate:.2f}", f"{s.fall_rate:.2f}"]
        cells += [f"{s.mean_final_distance:.3f}"] + [f"{s.tolerance:.3f}"] * tolerance
        print("| " + " | ".join(map(str, [*cells, f"{s.wall_time:.1f}"])) + " |", flush=True)
        if csv_fields is not None:
            rows.append(
                {
                    "robot": s.robot,
                    "seed": args.seed,
                    "n_episodes": s.n_episodes,
                    "success": s.success_rate,
                    "fall_rate": s.fall_rate,
                    "mean_final_distance": s.mean_final_distance,
                    "tolerance": s.tolerance,
                    "backend": s.backend,
                    **csv_fields(),
                    "wall_s": round(s.wall_time, 2),
                }
            )
    if csv_fields is not None and args.csv:
        with open(args.csv, "w", newline="") as out:
            writer = csv.DictWriter(out, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    return 0
