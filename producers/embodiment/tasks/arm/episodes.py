"""The arm task's episode functions: expert runs, demonstrations, evaluations.

The arm task's `tasks.episodes.TaskEpisodes` (the reach task's goals on ``arm.task``,
the expert with its gravity lead). Deterministic given ``seed``; MuJoCo C by default,
``backend="mjx"`` runs the same episodes under MJX.
"""

from __future__ import annotations

from producers.embodiment.tasks.arm.expert import plan
from producers.embodiment.tasks.arm.task import make_task
from producers.embodiment.tasks.episodes import TaskEpisodes
from producers.embodiment.tasks.reach.task import sample_goals

EPISODES = TaskEpisodes(make_task, sample_goals, plan, lambda task: task.tolerance_m)
evaluation_goals = EPISODES.evaluation_goals
run_expert_episodes = EPISODES.run_expert_episodes
demonstrations = EPISODES.demonstrations
evaluate_policy = EPISODES.evaluate_policy
