"""What the embodiment producer calls: expert runs, demonstrations, evaluations.

The reach task's `tasks.episodes.TaskEpisodes`: plain numpy results, no I/O. Every
function is deterministic given ``seed``: goals come from
``numpy.random.default_rng(seed)`` and the expert's IK restarts from
``ExpertConfig.seed``. The MuJoCo backend is the default; pass ``backend="mjx"`` to run
the same episodes under MJX (JAX must be installed).
"""

from __future__ import annotations

import numpy as np

from producers.embodiment.sim.episodes import (
    BACKENDS,
    Backend,
    Demonstrations,
    EpisodeStats,
    run_controller,
)
from producers.embodiment.sim.rollout import Controller
from producers.embodiment.tasks.episodes import TaskEpisodes
from producers.embodiment.tasks.reach.expert import ExpertConfig, plan
from producers.embodiment.tasks.reach.task import ReachConfig, ReachTask, make_task, sample_goals

__all__ = [
    "BACKENDS",
    "EPISODES",
    "Backend",
    "Demonstrations",
    "EpisodeStats",
    "demonstrations",
    "evaluate_policy",
    "evaluation_goals",
    "run_controller",
    "run_expert_episodes",
]


def _expert(task: ReachTask, goals: np.ndarray, config: ExpertConfig | None) -> Controller:
    return plan(task, goals, config or ExpertConfig())


EPISODES: TaskEpisodes[ReachTask, ReachConfig, ExpertConfig] = TaskEpisodes(
    make_task=make_task,
    sample_goals=sample_goals,
    plan=_expert,
    success_radius=lambda task: task.tolerance_m,
)
evaluation_goals = EPISODES.evaluation_goals
run_expert_episodes = EPISODES.run_expert_episodes
demonstrations = EPISODES.demonstrations
evaluate_policy = EPISODES.evaluate_policy
