"""The embodiment producer's paper experiments beyond the 812 pairs and leave-one-out.

- ``campaign``: ``embodiment.campaign.v1``, the seven-body campaign of paper §4.1
  (42 ordered pairs x 3 seeds, the pairwise protocol).
- ``diversity``: ``embodiment.diversity.v1``, the §4.4 grid (total source budget T split
  across k source bodies, volume-controlled, and the uncontrolled curve beside it).
- ``samebody``: ``embodiment.samebody.v1``, the §4.6 same-body control (X -> X among
  the cross-body pairs of three arms, n_adapt 5, ten seeds).

Each module holds its experiment's spec, the work items of its plan section (as
``(unit, seed, params)`` triples that ``plans.py`` wraps) and the function that computes
an item's measures with the machinery of ``transfer.py``. Every random draw is keyed by
``(purpose, body, seed)`` there, so a rerun gives the same rows.
"""

from __future__ import annotations

from typing import Any

KIND = "morphology"
SUCCESS: dict[str, Any] = {"type": "proportion", "trials": "n_eval"}
PAPER_BODIES: tuple[str, ...] = ("ur5e", "ur10e", "panda", "go2", "anymal_c", "spot", "g1")
"""The seven bodies of the campaign and of the diversity held-out set (paper §4.4: arms,
quadrupeds and a humanoid; the paper does not list them, this is our choice)."""

Unit = dict[str, str]
Triple = tuple[Unit, int, dict[str, Any]]
