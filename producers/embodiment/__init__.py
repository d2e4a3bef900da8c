"""The embodiment producer: the paper's 29-body benchmark in MuJoCo / MJX.

Simulation modules: ``robots`` (the suite and model loading), ``features``
(the 13 morphology features), ``welding``/``task_model``/``task`` (the reach
task, one definition for every body), ``expert`` (the DLS-IK demonstrator),
``backend_mujoco``/``backend_mjx`` (the two backends) and ``episodes`` (what
the producer calls).
"""

from .producer import EmbodimentProducer

__all__ = ["EmbodimentProducer"]
