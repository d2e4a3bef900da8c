"""The §4.6 same-body control on each class task: ``embodiment.samebody_<class>.v1``.

``embodiment.samebody.v2`` (``samebody_arm``) runs paper §4.6's design on the arms'
class task. Issue 22 asks for the same design, and the same bar, on the other classes:
three quadrupeds on the locomote-to-target task (``tasks/locomotion``) and three
humanoids on stand-and-reach (``tasks/humanoid``). Each ``ClassControl`` here is one of
them: all nine ordered pairs of its three bodies including X -> X, by seed, each row a
pairwise row (``pairwise.pairwise_item`` on the class's task) with the covariates of
``embodiment.samebody.v1``.

The bodies were chosen before any control row existed, on the experts and the scratch
calibration alone (docs/tasks.md): per class the three with a competent expert whose
scratch success at n_adapt 30 lies inside the band and which differ most in size, so
that a cross-body pair is a different body and not a near copy (go2 0.28, anymal_c 0.32,
spot 0.14; g1 0.19, robotis_op3 0.43, fourier_n1 0.56).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from schemas import ExperimentSpec

from ..policies import transfer
from . import Triple, pairwise, samebody

COVARIATES = {
    "same_body": "bool",
    "distance": "real",
    "source_class": "category",
    "target_class": "category",
}


@dataclass(frozen=True)
class ClassControl:
    """One class's same-body control: its plan key, experiment, task and bodies."""

    key: str  # the plan's experiment key, e.g. "samebody_quadruped"
    name: str  # the experiment's name
    task: str  # the ``tasks.family`` name
    bodies: tuple[str, ...]  # the three bodies of the registered plan
    allowed: tuple[str, ...]  # every body the task is defined for
    what: str  # the task in words, for the spec's description

    @property
    def spec(self) -> ExperimentSpec:
        return pairwise.pair_spec(
            self.name,
            f"same-body control (paper 4.6) on {self.what}: frozen-core transfer X -> X "
            "beside the cross-body pairs of three bodies, n_adapt 5, ten seeds",
            COVARIATES,
        )

    def protocol(self) -> dict[str, Any]:
        """The policy choices that fix the rows beside the budget (docs/policy.md)."""
        from ..tasks.family import family

        fam = family(self.task)
        return {
            "task_frame": transfer.frame_width(self.task),
            "interface": fam.interface,
            "encoder_sees_task_frame": False,
            "demo_noise": fam.demo_noise,
        }

    def items(
        self, bodies: Sequence[str], seeds: Sequence[int], budget: dict[str, Any]
    ) -> list[Triple]:
        """Every ordered pair of the bodies, X -> X included, by seed, source, target."""
        return samebody.items(bodies, seeds, budget)

    def measures(
        self, unit: Mapping[str, str], seed: int, budget: transfer.Budget
    ) -> dict[str, float | int]:
        return pairwise.pairwise_item(unit["source"], unit["target"], seed, budget, self.task)


def _quadruped() -> ClassControl:
    from ..tasks.locomotion.task import QUADRUPEDS

    return ClassControl(
        key="samebody_quadruped",
        name="embodiment.samebody_quadruped.v1",
        task="locomotion",
        bodies=("go2", "anymal_c", "spot"),
        allowed=QUADRUPEDS,
        what="the quadrupeds' locomote-to-target task",
    )


def _humanoid() -> ClassControl:
    from ..tasks.humanoid.task import HUMANOIDS

    return ClassControl(
        key="samebody_humanoid",
        name="embodiment.samebody_humanoid.v1",
        task="humanoid",
        bodies=("g1", "robotis_op3", "fourier_n1"),
        allowed=HUMANOIDS,
        what="the humanoids' stand-and-reach task",
    )


CONTROLS: dict[str, ClassControl] = {c.key: c for c in (_quadruped(), _humanoid())}
"""The class controls by plan key."""


DOSE_KEY = "samebody_dose"
DOSE_NAME = "embodiment.samebody_dose.v1"
DOSE_LEVELS: tuple[int, ...] = (50, 200, 800)
"""The source's pretraining demonstrations at the three levels of the dose-response check
(issue 22 #4): a quarter of the budget's 200, the budget's, and four times it."""

DOSE_SPEC = ExperimentSpec.model_validate(
    {
        "name": DOSE_NAME,
        "description": "dose-response of the same-body control on the arm task: X -> X "
        "frozen-core transfer with the source pretrained on 50, 200 or 800 demonstrations, "
        "n_adapt 5, ten seeds",
        "unit_keys": ["target", "n_source"],
        "replicate_key": "seed",
        "measures": dict(pairwise.SPEC.model_dump()["measures"]),
        "covariates": {"n_source_demos": "real", "target_class": "category"},
        "entities": {"target": pairwise.KIND},
    }
)


def dose_items(bodies: Sequence[str], seeds: Sequence[int], budget: dict[str, Any]) -> list[Triple]:
    """Each body X -> X at each level of ``DOSE_LEVELS``, by seed, body, level."""
    return [
        ({"target": body, "n_source": str(level)}, seed, {"budget": budget})
        for seed in seeds
        for body in bodies
        for level in DOSE_LEVELS
    ]


def dose_measures(
    unit: Mapping[str, str], seed: int, budget: transfer.Budget
) -> dict[str, float | int]:
    """The same-body pair of ``unit["target"]`` on the arm task, the source pretrained on
    ``unit["n_source"]`` demonstrations (the rest of ``budget`` as given)."""
    import dataclasses

    level = int(unit["n_source"])
    if level not in DOSE_LEVELS:
        raise ValueError(f"n_source: {level} is not one of the levels {DOSE_LEVELS}")
    dosed = dataclasses.replace(budget, n_source=level)
    body = unit["target"]
    return pairwise.pairwise_item(body, body, seed, dosed, "arm")
