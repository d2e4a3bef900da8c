"""What the embodiment producer calls for locomotion: expert runs, demonstrations, evaluations.

The locomotion task's `tasks.episodes.TaskEpisodes`: the same functions and signatures
as ``tasks.reach.episodes``, so the policy code switches between tasks by module. Plain
numpy results, no I/O; every function is deterministic given ``seed`` (targets from
``numpy.random.default_rng(seed)``; the expert has no randomness). The MuJoCo backend
is the default; ``backend="mjx"`` runs the same episodes under MJX.

``python -m producers.embodiment.tasks.locomotion.episodes --expert [--episodes 50]
[--seed 0]`` prints the expert's success per body (docs/locomotion.md).
"""

from __future__ import annotations

from producers.embodiment.tasks.episodes import TaskEpisodes, expert_main, one_of
from producers.embodiment.tasks.locomotion.expert import plan
from producers.embodiment.tasks.locomotion.task import QUADRUPEDS, make_task, sample_goals

EPISODES = TaskEpisodes(
    make_task,
    sample_goals,
    plan,
    lambda task: task.success_radius,
    one_of("locomotion", QUADRUPEDS),
)
evaluation_goals = EPISODES.evaluation_goals
run_expert_episodes = EPISODES.run_expert_episodes
demonstrations = EPISODES.demonstrations
evaluate_policy = EPISODES.evaluate_policy


def main(argv: list[str] | None = None) -> int:
    return expert_main(argv, EPISODES, "locomotion", QUADRUPEDS)


if __name__ == "__main__":
    raise SystemExit(main())
