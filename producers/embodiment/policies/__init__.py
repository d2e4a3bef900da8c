"""Policies: the networks that act on a task, and how they are trained and moved.

- ``frozen_core``: the frozen-core behaviour-cloning policy of paper §3.2 (a
  per-morphology encoder and head around a shared trunk and skill embedding), in JAX +
  optax; it imports nothing else of ``producers.embodiment``.
- ``graph``: the morphology-equivariant message-passing policy of paper §4.7 over each
  arm's kinematic tree (one weight set for every body), its behaviour cloning on a
  batch mixing bodies, and its closed-loop evaluation on the reach task.
- ``transfer``: the arms built from it on a task family (reach by default, or
  locomotion: ``tasks.family``): source training, frozen-core transfer, scratch,
  conditioned multi-source pretraining (reach) and closed-loop evaluation, every draw
  keyed by ``(purpose, body, seed)``, and the ``Budget`` of a campaign.

Layering: sim <- tasks <- policies <- experiments <- producer/plans; modules here
import ``sim`` and ``tasks`` and nothing above them.
"""
