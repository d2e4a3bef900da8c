"""The embodiment producer: the paper's 29-body benchmark in MuJoCo / MJX.

Sub-packages, each importing only those before it (``tests/test_architecture.py``):

- ``sim``: the bodies (``robots``, ``features``), their task models (``welding``,
  ``task_model``) and the two backends (``backend_mujoco``, ``backend_mjx``);
- ``tasks``: the reach task, its expert and episodes (``tasks.reach``);
- ``policies``: the frozen-core behaviour-cloning policy and its training and transfer;
- ``experiments``: the paper's experiments, one module each, computing an item's
  measures;

with ``producer`` (the producer protocol) and ``plans`` (plans as data,
``plans/*.json``) on top.
"""

from .producer import EmbodimentProducer

__all__ = ["EmbodimentProducer"]
