"""``embodiment.campaign.v1``: the seven-body campaign of paper §4.1.

All 42 ordered pairs of ``PAPER_BODIES`` at three seeds (126 rows, 42 units), each row
exactly a pairwise row (``pairwise.pairwise_item``: frozen-core transfer against
scratch, budget ``full``). A row depends only on its pair, seed and budget, never on the
other bodies of the plan, so the seed-0 rows equal the 812-pair rows of the same pairs.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..policies import transfer
from . import Triple, pairwise

NAME = "embodiment.campaign.v1"

SPEC = pairwise.pair_spec(
    NAME,
    "seven-body campaign (paper 4.1): frozen-core BC transfer over the 42 ordered pairs of "
    "seven bodies, three seeds each",
)


def items(bodies: Sequence[str], seeds: Sequence[int], budget: dict[str, Any]) -> list[Triple]:
    """Every ordered pair of distinct bodies at every seed (``pairwise.ordered_pair_items``)."""
    return pairwise.ordered_pair_items(bodies, seeds, budget)


def measures(unit: dict[str, str], seed: int, budget: transfer.Budget) -> dict[str, float | int]:
    return pairwise.pairwise_item(unit["source"], unit["target"], seed, budget)
