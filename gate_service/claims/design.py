"""The resampling scheme a claim's units imply (DESIGN §5, "the design chooses the scheme").

The rule, over the claim's units after `where` (a frame):

- The *roles* are the unit keys that name a sampled entity: the keys the
  experiment maps in `entities`, or, where it maps none, every unit key; the
  replicate key (seeds counted as units) is never a role, and a key with a
  single level in the frame is a constant, not a role. Other unit keys are
  fixed conditions (a design, a k).
- A role *groups* when some level of it holds two or more units.
- Two grouping roles *cross* when a level of each recurs with two or more
  levels of the other (a source paired with several targets and a target with
  several sources). The first crossing pair, in unit-key order, decides:
  both roles over one entity set (not declared of different kinds, and some
  entity occurs in both roles) -> ``shared``, one
  multiplicity per entity used in both roles (the dyadic bootstrap); over
  different sets -> ``crossed``.
- Otherwise, a grouping role -> ``cluster`` by it (the one with the fewest
  levels where several nest).
- Otherwise -> ``iid``.

A stated scheme weaker than the design's (`weaker`) is refused unless the
spec gives `scheme_exception`; `resampling.resampling` applies it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .frame import Frame, IntArray

#: Scheme strength on one design: iid and stratified ignore every grouping.
STRENGTH = {"iid": 0, "stratified": 0, "cluster": 1, "crossed": 2, "shared": 3}


@dataclass(frozen=True)
class Design:
    """The scheme the units imply.

    Attributes:
        kind: iid | cluster | crossed | shared.
        keys: the scheme's keys (0, 1 or 2).
        reason: one clause saying why, for the verdict.
    """

    kind: str
    keys: tuple[str, ...]
    reason: str

    def text(self) -> str:
        keys = f" over {list(self.keys)}" if self.keys else ""
        return f"{self.kind}{keys} ({self.reason})"


def roles(frame: Frame) -> list[str]:
    """The unit keys that name sampled entities (module docstring), in unit-key order."""
    experiment = frame.experiment
    declared = experiment.entities
    return [
        name
        for name in frame.unit
        if name != experiment.replicate_key and (not declared or name in declared)
    ]


def _crosses(first: IntArray, second: IntArray) -> bool:
    """Whether a level of each key occurs with two or more levels of the other."""
    cells = np.unique(np.stack([first, second]), axis=1)
    per_first = np.bincount(cells[0])
    per_second = np.bincount(cells[1])
    return bool(per_first.max() >= 2 and per_second.max() >= 2)


def _one_set(frame: Frame, first: str, second: str) -> bool:
    """Both roles draw from one set: no kinds declared apart, and an entity in both roles.

    Disjoint levels (4 source bodies never targets, 12 targets never sources) are two
    sets even of one kind: a shared multiplicity over their union would leave the
    number of drawn sources random and the source effect's variance under-counted.
    """
    kinds = frame.experiment.entities
    if first in kinds and second in kinds and kinds[first] != kinds[second]:
        return False
    return bool(set(frame.keys(first)) & set(frame.keys(second)))


def design_scheme(frame: Frame) -> Design:
    """The scheme the frame's units imply (module docstring)."""
    grouping: list[tuple[str, IntArray, int, int]] = []
    for name in roles(frame):
        codes = frame.codes(name)
        counts = np.bincount(codes)
        if counts.size >= 2 and int(counts.max()) >= 2:
            grouping.append((name, codes, int(counts.size), int(counts.max())))
    for i, (first, codes_a, levels_a, _) in enumerate(grouping):
        for second, codes_b, levels_b, _ in grouping[i + 1 :]:
            if not _crosses(codes_a, codes_b):
                continue
            if _one_set(frame, first, second):
                kind = frame.experiment.entities.get(first)
                what = f"one entity set ({kind})" if kind else "one set of levels"
                return Design(
                    "shared",
                    (first, second),
                    f"units are pairs of {first!r} and {second!r}, two roles over {what}: a "
                    "unit's two entities each recur in other units in either role",
                )
            return Design(
                "crossed",
                (first, second),
                f"{first!r} ({levels_a} levels) and {second!r} ({levels_b} levels) are two "
                "crossed roles over different sets",
            )
    if grouping:
        name, _, levels, most = min(grouping, key=lambda g: g[2])
        return Design(
            "cluster",
            (name,),
            f"several units per level of {name!r} ({levels} levels, up to {most} units each)",
        )
    return Design("iid", (), "no role's level holds more than one unit")


def weaker(kind: str, keys: tuple[str, ...], design: Design) -> bool:
    """Whether a stated scheme ignores a dependence the design has.

    Weaker: iid or stratified on any grouped design, a cluster by another key
    than the design's one, one-way on a crossed or shared design, and crossed
    on a shared design.
    """
    if design.kind == "iid":
        return False
    if STRENGTH[kind] < STRENGTH[design.kind]:
        return True
    if design.kind == "cluster" and kind == "cluster":
        return tuple(keys) != design.keys
    if kind in ("crossed", "shared"):
        return not set(design.keys) <= set(keys)
    return False
