"""Simulation: the bodies, their models, and the two backends that run any task.

- ``robots``: the 29 bodies (paper Table 1) and how their Menagerie models load;
  ``features``: the 13 morphology features of paper §3.1, computed from those models.
  Both live here, as the body registry, because the features are measured on the welded
  models this package builds.
- ``welding``, ``task_model``: a body's own ``MjSpec`` edited into its fixed-base,
  contact-free task model, and the constants derived from it.
- ``rollout``: the ``Task`` protocol a backend runs, the controller protocol and the
  ``Rollout`` a batch returns; ``backend_mujoco`` (MuJoCo C, the CPU default) and
  ``backend_mjx`` (MJX under ``vmap`` and ``lax.scan``, for GPUs); ``episodes``: what
  every task's episode functions share (backend choice, checks, the two summaries).

Layering (``tests/test_architecture.py``): sim <- tasks <- policies <- experiments <-
producer/plans. Modules here import nothing else of ``producers.embodiment``.
"""
