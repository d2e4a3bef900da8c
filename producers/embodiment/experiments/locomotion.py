"""``embodiment.locomotion.v1``: frozen-core transfer on the locomotion task (paper §4.5).

The ``locomotion`` plan's four quadrupeds of paper §4.5 (go2, unitree_a1, unitree_go1,
anymal_c), all 12 ordered pairs at three seeds (36 rows, 12 units); a plan may name any
of the seven bodies the task is defined for (``BODIES``). A row is computed exactly like a pairwise row
(``pairwise.pairwise_item``: the source actor cloned from its own demonstrations, its
frozen core under a fresh target encoder and head cloned from ``n_adapt`` target
demonstrations, against scratch on the same demonstrations), with the same policy code
and budget; only the task differs: the locomote-to-target task of
``tasks/locomotion`` (gravity and contacts on, a floating base on a flat floor) instead
of reach. ``success_scratch`` is the target's from-scratch success at that seed, so the
rows carry the scratch success per body the paper reports.

``embodiment.locomotion_expert.v1`` records the locomotion expert's success per body
(the task is solvable by the demonstrator the policies imitate).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from schemas import ExperimentSpec

from ..policies import transfer
from ..tasks.locomotion.task import QUADRUPEDS
from . import KIND, SUCCESS, Triple, pairwise

NAME = "embodiment.locomotion.v1"
EXPERT_NAME = "embodiment.locomotion_expert.v1"
TASK = "locomotion"  # the ``tasks.family`` name
BODIES: tuple[str, ...] = QUADRUPEDS
"""The bodies the locomotion task is defined for: all seven quadrupeds (issue 22; paper
§4.5's four, go2, unitree_a1, unitree_go1, anymal_c, are the ``locomotion`` plan's)."""

SPEC = pairwise.pair_spec(
    NAME,
    "frozen-core BC transfer on the locomote-to-target task (paper 4.5): the 12 ordered "
    "pairs of four quadrupeds, three seeds each",
)

EXPERT_SPEC = ExperimentSpec.model_validate(
    {
        "name": EXPERT_NAME,
        "description": "the locomotion expert's success per quadruped (paper 4.5's task)",
        "unit_keys": ["robot"],
        "replicate_key": "seed",
        "measures": {
            "success": SUCCESS,
            "n_eval": {"type": "count"},
            "mean_final_distance": {"type": "real"},
            "success_radius": {"type": "real"},
        },
        "covariates": {"robot_class": "category"},
        "entities": {"robot": KIND},
    }
)


def items(bodies: Sequence[str], seeds: Sequence[int], budget: dict[str, Any]) -> list[Triple]:
    """Every ordered pair of distinct bodies at every seed (``pairwise.ordered_pair_items``)."""
    return pairwise.ordered_pair_items(bodies, seeds, budget)


def measures(unit: dict[str, str], seed: int, budget: transfer.Budget) -> dict[str, float | int]:
    return pairwise.pairwise_item(unit["source"], unit["target"], seed, budget, TASK)
