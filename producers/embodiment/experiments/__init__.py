"""Experiments: the paper's experiments, one module each, built from ``policies``.

- ``pairwise``: ``embodiment.pairwise.v1``, frozen-core transfer over ordered pairs
  (paper §4.3; the 812-pair suite).
- ``loo``: ``embodiment.loo.v1``, the leave-one-morphology-out oracle (paper §4.2).
- ``campaign``: ``embodiment.campaign.v1``, the seven-body campaign of paper §4.1
  (42 ordered pairs x 3 seeds, the pairwise protocol).
- ``diversity``: ``embodiment.diversity.v1``, the §4.4 grid (total source budget T split
  across k source bodies, volume-controlled, and the uncontrolled curve beside it).
- ``samebody``: ``embodiment.samebody.v1``, the §4.6 same-body control (X -> X among
  the cross-body pairs of three arms, n_adapt 5, ten seeds).
- ``graphpolicy``: ``embodiment.graphpolicy.v1``, the §4.7 graph policy cloned on 12
  fixed-base arms and run zero-shot on the 13th (leave one arm out, three seeds).

``pairwise`` and ``loo`` hold the function that computes an item's measures;
``pairwise.pair_spec`` builds the spec of every experiment over ordered pairs (the 812
pairs, the campaign, the same-body control); the leave-one-out spec is in
``producer.py``. The three later modules each
hold their experiment's spec, the work items of its plan section (as
``(unit, seed, params)`` triples that ``plans.py`` wraps) and the function that computes
an item's measures (with ``pairwise`` or ``loo``). Every random draw is keyed by
``(purpose, body, seed)`` in ``policies.transfer``, so a rerun gives the same rows.

Layering: sim <- tasks <- policies <- experiments <- producer/plans; modules here import
``sim``, ``tasks`` and ``policies`` and nothing above them.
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
