"""``embodiment.samebody.v1``: the same-body control of paper §4.6.

Three arms (``ur5e``, ``ur10e``, ``panda``), all nine ordered pairs *including* X -> X,
ten seeds (90 rows), target budget ``n_adapt`` 5 (the rest ``full``). A same-body row is
a pairwise row whose source is the target: the source actor is trained on
``n_source`` source-role demonstrations of the body, its frozen core moved under a fresh
encoder and head cloned from the 5 adaptation demonstrations (drawn under another
purpose, so not the source's own), and compared with scratch on those 5.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

from ..policies import transfer
from . import Triple, pairwise

NAME = "embodiment.samebody.v1"
BODIES: tuple[str, ...] = ("ur5e", "ur10e", "panda")

SPEC = pairwise.pair_spec(
    NAME,
    "same-body control (paper 4.6): frozen-core transfer X -> X beside the cross-body "
    "pairs of three arms, n_adapt 5, ten seeds",
    {
        "same_body": "bool",
        "distance": "real",
        "source_class": "category",
        "target_class": "category",
    },
)


def items(bodies: Sequence[str], seeds: Sequence[int], budget: dict[str, Any]) -> list[Triple]:
    """Every ordered pair of the bodies, X -> X included, by seed, source, target."""
    return [
        ({"source": s, "target": t}, seed, {"budget": budget})
        for seed in seeds
        for s, t in itertools.product(bodies, repeat=2)
    ]


def measures(unit: dict[str, str], seed: int, budget: transfer.Budget) -> dict[str, float | int]:
    return pairwise.pairwise_item(unit["source"], unit["target"], seed, budget)
