"""Tasks: what an episode asks of a body, and the expert that demonstrates it.

- ``reach``: the fixed-base reach task for all 29 bodies (``reach.task``), its DLS-IK
  expert (``reach.expert``) and the episode, demonstration and evaluation functions
  (``reach.episodes``).
- ``locomotion``: the quadrupeds' locomote-to-target task of paper §4.5 (floating base,
  floor, contacts; ``locomotion.task``, go2's PD layer in ``locomotion.body``), its trot
  expert (``locomotion.expert``, parameters from ``locomotion.search`` in
  ``gaits.json``) and the same episode functions (``locomotion.episodes``);
  ``docs/locomotion.md``.
- ``arm``: the arms' class task, reach with gravity on (the 14 fixed-base arms; the
  reach model with gravity on and ``gravcomp`` cleared, ``arm.task``), its IK expert with
  a gravity lead (``arm.expert``) and its episode functions (``arm.episodes``);
  ``docs/tasks.md``.
- ``episodes``: `TaskEpisodes`, the expert runs, demonstrations and evaluations of any
  task from its four parts (a new task package defines one and exposes its methods).
- ``family``: what the policy code needs of a task (its goals, expert, skip pairs, the
  actuators DART shakes), so ``policies.transfer`` runs the same arms on either task.

Each task satisfies ``sim.rollout.Task``, so both backends run it unchanged. Layering:
sim <- tasks <- policies <- experiments <- producer/plans; modules here import ``sim``
and nothing else of ``producers.embodiment``.
"""
