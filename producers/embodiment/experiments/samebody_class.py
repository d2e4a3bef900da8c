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
spot 0.14; g1 0.19, robotis_op3 0.43, fourier_n1 0.56). The quadrupeds' scratch at the
control's own budget (n_adapt 5, seeds 0 and 100; docs/tasks.md) then put go2 at the
floor (0.00 and 0.00), where no design can show a same-body advantage, so unitree_a1
(0.41, the Unitree body furthest off the floor) took its place before any quadruped
control row existed; anymal_c (0.23) and spot (0.05) stayed.

``samebody_arm_v3`` (``embodiment.samebody.v3``) is the arm control of
``embodiment.samebody.v2`` with the source cloned from ``ARM_N_SOURCE`` demonstrations;
``samebody_arm_v4`` (``embodiment.samebody.v4``) adds ``ARM_N_EVAL`` evaluation episodes;
``samebody_arm_v5`` (``embodiment.samebody.v5``) narrows the interface to ``ARM_INTERFACE``;
``samebody_arm_v6`` (``embodiment.samebody.v6``) makes each item the mean of
``ARM_RESTARTS`` adaptation restarts under the one source.

``samebody_quadruped_v2`` (``embodiment.samebody_quadruped.v2``) runs the quadruped control
on the task-frame path (``QUADRUPED_TASK_FRAME``, ``QUADRUPED_ENCODER_WIDTH``) with the
bodies chosen on scratch under it (``QUADRUPED_V2_BODIES``).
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
    # Budget fields this control fixes, e.g. (("n_source", 800),): the plan's budget must
    # say the same; the others are the budget's, whatever they are
    fixed: tuple[tuple[str, int], ...] = ()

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
            **dict(self.fixed),
        }

    def check_budget(self, budget: transfer.Budget) -> None:
        """Refuse a budget that does not say what the control fixes (``fixed``)."""
        for field, value in self.fixed:
            if getattr(budget, field) != value:
                raise ValueError(
                    f"budget.{field}: experiments.{self.key} fixes it at {value}, "
                    f"got {getattr(budget, field)}"
                )

    def items(
        self, bodies: Sequence[str], seeds: Sequence[int], budget: dict[str, Any]
    ) -> list[Triple]:
        """Every ordered pair of the bodies, X -> X included, by seed, source, target."""
        return samebody.items(bodies, seeds, budget)

    def measures(
        self, unit: Mapping[str, str], seed: int, budget: transfer.Budget
    ) -> dict[str, float | int]:
        self.check_budget(budget)
        return pairwise.pairwise_item(unit["source"], unit["target"], seed, budget, self.task)


def _quadruped() -> ClassControl:
    from ..tasks.locomotion.task import QUADRUPEDS

    return ClassControl(
        key="samebody_quadruped",
        name="embodiment.samebody_quadruped.v1",
        task="locomotion",
        bodies=("unitree_a1", "anymal_c", "spot"),
        allowed=QUADRUPEDS,
        what="the quadrupeds' locomote-to-target task",
    )


def _quadruped_v2() -> ClassControl:
    """``embodiment.samebody_quadruped.v2``: the quadruped control on the task-frame path
    (``QUADRUPED_TASK_FRAME``, ``QUADRUPED_ENCODER_WIDTH``) and its bodies."""
    from ..tasks.locomotion.task import QUADRUPEDS

    return ClassControl(
        key="samebody_quadruped_v2",
        name="embodiment.samebody_quadruped.v2",
        task="locomotion",
        bodies=QUADRUPED_V2_BODIES,
        allowed=QUADRUPEDS,
        what=(
            "the quadrupeds' locomote-to-target task, the observation's "
            f"{QUADRUPED_TASK_FRAME} body-independent columns read by the trunk alone, "
            f"the encoder's code {QUADRUPED_ENCODER_WIDTH} wide"
        ),
        fixed=(
            ("task_frame", QUADRUPED_TASK_FRAME),
            ("encoder_width", QUADRUPED_ENCODER_WIDTH),
        ),
    )


QUADRUPED_TASK_FRAME = 14
"""The quadrupeds' task frame from ``embodiment.samebody_quadruped.v2`` on (docs/policy.md,
quadrupeds "Fourth round"): the last 14 of the locomotion observation's ``2 nu + 14``
numbers (gravity, the base's velocities, the target in the base frame, ...), which are
in the same normalised units on every body, go to the trunk as they are and are hidden
from the encoder, as the arm task's goal and hand are."""

QUADRUPED_ENCODER_WIDTH = 64
"""The quadrupeds' encoder code width from ``embodiment.samebody_quadruped.v2`` on: on the
probe seeds 100-105 the same-body bonus was positive on all six (+0.033 to +0.160) at 64,
against +0.037/+0.040 at 16 and +0.103/-0.007 at 32 (seeds 100, 101)."""

QUADRUPED_V2_BODIES = ("anymal_c", "anymal_b", "unitree_go1")
"""The v2 control's bodies, chosen on scratch alone under its path (n_adapt 5, seeds
100-105; docs/tasks.md): mean scratch anymal_b 0.383, anymal_c 0.087, unitree_go1 0.050
kept or took the places of unitree_a1 (0.040) and spot (0.000), below the floor of 0.05."""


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


def _arm(version: int, what: str, fixed: tuple[tuple[str, int], ...]) -> ClassControl:
    """The arm control ``embodiment.samebody.v<version>``: v2's design and bodies with the
    budget fields ``fixed``."""
    from ..tasks.arm.task import ARMS

    return ClassControl(
        key=f"samebody_arm_v{version}",
        name=f"embodiment.samebody.v{version}",
        task="arm",
        bodies=samebody.BODIES,
        allowed=ARMS,
        what=f"the arm task (reach with gravity on), {what}",
        fixed=fixed,
    )


def _arm_versions() -> tuple[ClassControl, ...]:
    source = "the source cloned from 800 demonstrations"
    evaluated = f"{source}, each policy evaluated on 200 episodes"
    narrow = (("n_source", ARM_N_SOURCE), ("n_eval", ARM_N_EVAL), ("interface", ARM_INTERFACE))
    return (
        _arm(3, source, (("n_source", ARM_N_SOURCE),)),
        _arm(4, evaluated, (("n_source", ARM_N_SOURCE), ("n_eval", ARM_N_EVAL))),
        _arm(5, f"{evaluated}, a body/core interface 8 wide", narrow),
        _arm(
            6,
            f"{evaluated}, a body/core interface 8 wide, each item the mean of "
            f"{ARM_RESTARTS} adaptation restarts",
            (*narrow, ("restarts", ARM_RESTARTS)),
        ),
    )


ARM_INTERFACE = 8
"""The arm task's body/core interface width from ``embodiment.samebody.v5`` on
(docs/policy.md): on the probe seeds 100-105, at v4's budget, interface 8 gave a mean
same-body bonus of +0.126 against +0.034 at 16 (6 of 6 seeds positive against 5 of 6),
the scratch arms unchanged (0.046-0.068 against 0.052-0.071). v5 runs on seeds 20-29."""

ARM_RESTARTS = 4
"""Adaptation restarts per item from ``embodiment.samebody.v6`` on (docs/policy.md,
"Restarts"): v5's per-seed bonus had a standard deviation of 0.098, its binomial part
0.017. On the probe seeds 100-105 at v5's budget the restarts of one seed spread by 0.061
(standard deviation of the bonus between restarts), and the seeds' bonus, 0.088 for
restart 0 alone, fell to 0.053 as the mean of four. Four was set by cost (an item costs
about twice v5's) and the rule to run v6 (the four-restart spread at most 0.75 of restart
0's) before the probe was read; v6 runs on seeds 30-39."""

ARM_N_SOURCE = 800
"""The arm task's source pretraining demonstrations from ``embodiment.samebody.v3`` on
(docs/policy.md, "The source's demonstrations"): chosen on the arm control's probe seeds
100-102 (the same-body bonus +0.057 at 800 against +0.037 at 200) and on the
dose-response check, before any tested claim ran on the arm task."""

ARM_N_EVAL = 200
"""The arm task's evaluation episodes per policy from ``embodiment.samebody.v4`` on
(docs/policy.md): v3's per-seed bonus had a standard deviation of 0.047, of which the
50-episode binomial noise of the transfer successes alone is about 0.032; 200 episodes
cut that part to a quarter. Chosen from v3's variance, not from its verdict; v4 runs on
seeds (10-19) that no earlier control used."""


CONTROLS: dict[str, ClassControl] = {
    c.key: c for c in (_quadruped(), _quadruped_v2(), _humanoid(), *_arm_versions())
}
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
