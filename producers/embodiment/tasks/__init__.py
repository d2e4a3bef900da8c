"""Tasks: what an episode asks of a body, and the expert that demonstrates it.

- ``reach``: the fixed-base reach task for all 29 bodies (``reach.task``), its DLS-IK
  expert (``reach.expert``) and the episode, demonstration and evaluation functions
  (``reach.episodes``). A second task (locomotion) goes beside it as its own sub-package.

Each task satisfies ``sim.rollout.Task``, so both backends run it unchanged. Layering:
sim <- tasks <- policies <- experiments <- producer/plans; modules here import ``sim``
and nothing else of ``producers.embodiment``.
"""
