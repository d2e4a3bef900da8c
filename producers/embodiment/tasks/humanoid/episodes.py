"""The humanoid task's episode functions: expert runs, demonstrations, evaluations.

The stand-and-reach task's `tasks.episodes.TaskEpisodes`. Deterministic given ``seed``;
MuJoCo C by default, ``backend="mjx"`` runs the same episodes under MJX.

``python -m producers.embodiment.tasks.humanoid.episodes --expert [--episodes 50]
[--seed 0] [--csv PATH] [bodies...]`` prints the expert's success per body, and with
``--csv`` writes the table (``data/embodiment.humanoid_expert.v1.csv``, docs/tasks.md).
"""

from __future__ import annotations

import dataclasses
import json

from producers.embodiment.tasks.episodes import TaskEpisodes, expert_main, one_of
from producers.embodiment.tasks.humanoid import task as humanoid
from producers.embodiment.tasks.humanoid.expert import plan
from producers.embodiment.tasks.humanoid.task import HUMANOIDS, make_task, sample_goals

EPISODES = TaskEpisodes(
    make_task, sample_goals, plan, lambda task: task.tolerance_m, one_of("humanoid", HUMANOIDS)
)
evaluation_goals = EPISODES.evaluation_goals
run_expert_episodes = EPISODES.run_expert_episodes
demonstrations = EPISODES.demonstrations
evaluate_policy = EPISODES.evaluate_policy


def _csv_fields() -> dict[str, object]:
    return {
        "robot_class": "humanoid",
        "task_version": humanoid.TASK_VERSION,
        "config": json.dumps(dataclasses.asdict(humanoid.DEFAULT_CONFIG)),
    }


def main(argv: list[str] | None = None) -> int:
    return expert_main(
        argv, EPISODES, "humanoid", HUMANOIDS, tolerance=True, csv_fields=_csv_fields
    )


if __name__ == "__main__":
    raise SystemExit(main())
