"""What the embodiment producer calls: expert runs, demonstrations, evaluations.

The reach task's `tasks.episodes.TaskEpisodes`: plain numpy results, no I/O. Every
function is deterministic given ``seed``: goals come from
``numpy.random.default_rng(seed)`` and the expert's IK restarts from
``ExpertConfig.seed``. The MuJoCo backend is the default; pass ``backend="mjx"`` to run
the same episodes under MJX (JAX must be installed). ``run_controller`` (any controller
on a batch of goals) is ``sim.episodes``'s, here for the policy code.
"""

from __future__ import annotations

import numpy as np

from producers.embodiment.sim.episodes import run_controller as run_controller
from producers.embodiment.sim.rollout import Controller
from producers.embodiment.tasks.episodes import TaskEpisodes
from producers.embodiment.tasks.reach.expert import ExpertConfig, plan
from producers.embodiment.tasks.reach.task import ReachTask, make_task, sample_goals


def _expert(task: ReachTask, goals: np.ndarray, config: ExpertConfig | None) -> Controller:
    return plan(task, goals, config or ExpertConfig())


EPISODES = TaskEpisodes(make_task, sample_goals, _expert, lambda task: task.tolerance_m)
evaluation_goals = EPISODES.evaluation_goals
run_expert_episodes = EPISODES.run_expert_episodes
demonstrations = EPISODES.demonstrations
evaluate_policy = EPISODES.evaluate_policy
