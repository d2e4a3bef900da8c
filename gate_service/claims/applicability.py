"""Which of a `beats_baseline` claim's listed baselines could not apply, and what follows.

A listed baseline the data do not allow (a role the experiment does not declare, a
constant feature, a single class) is never skipped silently: it is a warning on the
verdict that says which role or field is missing. A claim that lists non-trivial
baselines and none of them applies has beaten nothing but zero: it is `inconclusive`.
Only a claim that lists no standard baseline (``baselines: []``: zero correlation alone)
is decided against zero.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from schemas.claims import BeatsBaselineClaim

from .baselines import STANDARD, WITHIN_CLASS, Predictions


def skipped_warnings(
    spec: BeatsBaselineClaim, standard: Sequence[Predictions], within: dict[str, Any]
) -> tuple[str, ...]:
    """One warning per listed baseline (or listed within_class check) that cannot apply."""
    warnings = [
        f"baseline {b.name} skipped: {b.note or 'its metric is undefined'}"
        for b in standard
        if b.competes and b.metric is None
    ]
    if WITHIN_CLASS in spec.baselines and within.get("ci") is None:
        warnings.append(f"check {WITHIN_CLASS} not applied: {within.get('note')}")
    return tuple(warnings)


def nothing_applies(spec: BeatsBaselineClaim, standard: Sequence[Predictions]) -> str | None:
    """The inconclusive reason when every listed standard baseline was skipped, else None."""
    listed = [b for b in standard if b.name in spec.baselines and b.name in STANDARD]
    if not listed or any(b.metric is not None for b in listed):
        return None
    names = ", ".join(b.name for b in listed)
    return (
        f"none of the listed baselines ({names}) applies to these data (see the warnings), "
        "so the claim could only be compared with zero correlation; list baselines: [] "
        "to claim only that"
    )
