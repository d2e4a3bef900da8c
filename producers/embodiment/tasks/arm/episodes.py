"""The arm task's episode functions: expert runs, demonstrations, evaluations.

The arm task's `tasks.episodes.TaskEpisodes` (the reach task's goals on ``arm.task``,
the expert with its gravity lead). Deterministic given ``seed``; MuJoCo C by default,
``backend="mjx"`` runs the same episodes under MJX.
"""

from __future__ import annotations

from producers.embodiment.sim.episodes import Backend, Demonstrations, EpisodeStats
from producers.embodiment.tasks.arm.expert import ExpertConfig, plan
from producers.embodiment.tasks.arm.task import ArmConfig, ArmTask, make_task
from producers.embodiment.tasks.episodes import TaskEpisodes
from producers.embodiment.tasks.reach.task import sample_goals

__all__ = [
    "EPISODES",
    "Backend",
    "Demonstrations",
    "EpisodeStats",
    "demonstrations",
    "evaluate_policy",
    "evaluation_goals",
    "run_expert_episodes",
]

EPISODES: TaskEpisodes[ArmTask, ArmConfig, ExpertConfig] = TaskEpisodes(
    make_task=make_task,
    sample_goals=sample_goals,
    plan=plan,
    success_radius=lambda task: task.tolerance_m,
)
evaluation_goals = EPISODES.evaluation_goals
run_expert_episodes = EPISODES.run_expert_episodes
demonstrations = EPISODES.demonstrations
evaluate_policy = EPISODES.evaluate_policy
