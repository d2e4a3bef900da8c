"""``embodiment.samebody.v2``: the §4.6 same-body control on the arm task.

The design of ``embodiment.samebody.v1`` (ur5e, ur10e, panda; all nine ordered pairs
including X -> X; ten seeds; n_adapt 5), run on the arms' class task (``tasks/arm``:
reach with gravity on, observation ending in a body-independent task frame that the
policy's trunk reads) instead of the gravity-free reach. A row is a pairwise row
(``pairwise.pairwise_item`` on ``TASK``): the source actor cloned from ``n_source``
source-role demonstrations, its frozen core under a fresh encoder and head cloned from
the target's 5 adaptation demonstrations, against scratch on the same 5.

``embodiment.arm_expert.v1`` records the arm task's expert success per body.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from schemas import ExperimentSpec

from ..policies import transfer
from . import KIND, SUCCESS, Triple, pairwise, samebody

NAME = "embodiment.samebody.v2"
EXPERT_NAME = "embodiment.arm_expert.v1"
TASK = "arm"  # the ``tasks.family`` name
BODIES: tuple[str, ...] = samebody.BODIES

SPEC = pairwise.pair_spec(
    NAME,
    "same-body control (paper 4.6) on the arm task (reach with gravity on): frozen-core "
    "transfer X -> X beside the cross-body pairs of three arms, n_adapt 5, ten seeds",
    {
        "same_body": "bool",
        "distance": "real",
        "source_class": "category",
        "target_class": "category",
    },
)

EXPERT_SPEC = ExperimentSpec.model_validate(
    {
        "name": EXPERT_NAME,
        "description": "the arm task's expert (IK, joint tracking, gravity lead) per arm",
        "unit_keys": ["robot"],
        "replicate_key": "seed",
        "measures": {
            "success": SUCCESS,
            "n_eval": {"type": "count"},
            "mean_final_distance": {"type": "real"},
            "tolerance": {"type": "real"},
        },
        "covariates": {"robot_class": "category"},
        "entities": {"robot": KIND},
    }
)


def protocol() -> dict[str, Any]:
    """The arm task's policy choices that fix its rows beside the budget (docs/policy.md)."""
    from ..tasks.family import family

    return {
        "task_frame": transfer.frame_width(TASK),
        "interface": family(TASK).interface,
        "encoder_sees_task_frame": False,
    }


def items(bodies: Sequence[str], seeds: Sequence[int], budget: dict[str, Any]) -> list[Triple]:
    """Every ordered pair of the bodies, X -> X included, by seed, source, target."""
    return samebody.items(bodies, seeds, budget)


def measures(unit: dict[str, str], seed: int, budget: transfer.Budget) -> dict[str, float | int]:
    return pairwise.pairwise_item(unit["source"], unit["target"], seed, budget, TASK)
