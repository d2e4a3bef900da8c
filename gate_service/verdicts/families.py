"""Multiplicity corrections for a family of claims: Holm (FWER) and Benjamini–Hochberg (FDR).

`holm`, `benjamini_hochberg` and `adjust` are pure functions over raw p-values, in
the order given; results are capped at 1 and monotone in the way each procedure
defines (step-down for Holm, step-up for BH). `family_adjustment` applies them to
the latest verdicts of a family's claims (the claim service's overlay).

Each member enters with the p its own verdict rests on (`decision_p`, set by the
evaluator: for a contrast the larger of the bootstrap and the sign-flip p, since
both must hold). A member without one (descriptive, inconclusive, or undefined)
still counts in m, at p = 1, so that the correction does not shrink as members
drop out; the family entry names those members (`without_p`).

A member decided at a look (docs/sequential.md) was tested at its look's level,
`look_alpha` (below alpha: 0.030 at an open-ended first look of alpha 0.05), not at
alpha. It enters the family with p x alpha / look_alpha (capped at 1), its p on
alpha's scale: a weighted Holm (or BH) with weights look_alpha / alpha <= 1, so a
member passes the family only where its adjusted p would pass at its own look's
level, and by Holm's step-down argument the family's false passes over all members
and looks stay within the sum of the true nulls' look levels over m0 (at most alpha
under the open-ended spending). A look that cannot cross (look_alpha 0) enters at 1.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from schemas import ClaimSpec, Verdict
from schemas.verdicts import DecisionP, FamilyAdjustment


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values: max over j ≤ i of (m − j + 1) p_(j)."""
    m = len(p_values)
    order = sorted(range(m), key=lambda i: (p_values[i], i))
    adjusted = [0.0] * m
    running = 0.0
    for rank, index in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p_values[index]))
        adjusted[index] = running
    return adjusted


def benjamini_hochberg(p_values: Sequence[float]) -> list[float]:
    """BH step-up adjusted p-values: min over j ≥ i of m p_(j) / j."""
    m = len(p_values)
    order = sorted(range(m), key=lambda i: (p_values[i], i))
    adjusted = [0.0] * m
    running = 1.0
    for rank in range(m - 1, -1, -1):
        index = order[rank]
        running = min(running, m * p_values[index] / (rank + 1))
        adjusted[index] = min(1.0, running)
    return adjusted


def adjust(p_values: Sequence[float], method: str) -> list[float]:
    if method == "holm":
        return holm(p_values)
    if method == "bh":
        return benjamini_hochberg(p_values)
    raise ValueError(f"family_correction: unknown method {method!r} (holm or bh)")


# ---------------------------------------------------------------- a family's verdicts


@dataclass(frozen=True)
class FamilyMember:
    """A registered claim as its family sees it: its spec and latest verdict (if any)."""

    name: str
    spec: ClaimSpec
    verdict: Verdict | None


def deciding_p(spec: ClaimSpec, verdict: Verdict) -> DecisionP | None:
    """The p a family adjusts for this member: its verdict's `decision_p`.

    A verdict stored before the field existed lacks it; it is computed from that
    verdict's own tests by the evaluator's function, never taken from p_boot alone.
    """
    if "decision_p" in verdict.model_fields_set:
        return verdict.decision_p
    from ..claims.deciding import decision_p  # verdicts stored before decision_p existed

    return decision_p(spec, verdict)


def _p_or_one(deciding: DecisionP | None) -> float:
    return 1.0 if deciding is None else deciding.p


def member_level(spec: ClaimSpec, verdict: Verdict) -> float:
    """The level `verdict` was decided at: its look's `look_alpha` (0 where its look could
    not cross), or `spec.alpha` for a verdict that is no look."""
    record = verdict.sequential
    return spec.alpha if record is None else min(record.look_alpha, spec.alpha)


def _on_alpha_scale(p: float, alpha: float, level: float) -> float:
    """A member's p as its family adjusts it: p x alpha / level, capped at 1."""
    return 1.0 if level <= 0.0 else min(1.0, p * alpha / level)


def family_adjustment(
    claims: Sequence[FamilyMember], spec: ClaimSpec, verdict: Verdict
) -> FamilyAdjustment | None:
    """`verdict` of the claim `spec` adjusted within its family (None outside any family).

    The family is every claim in `claims` with a verdict and the same `family`, plus
    this one. Each enters with its deciding p on its alpha's scale (module docstring); one
    without (descriptive, inconclusive, undefined) enters at p = 1. A pass whose adjusted
    p is not below alpha becomes a fail.
    """
    if spec.family is None:
        return None
    method: Literal["holm", "bh"] = spec.family_correction or "holm"
    members = [m for m in claims if m.verdict is not None and m.spec.family == spec.family]
    members = [m for m in members if m.name != spec.name]
    members.append(FamilyMember(spec.name, spec, verdict))
    members.sort(key=lambda m: m.name)
    deciding: dict[str, DecisionP | None] = {}
    for member in members:
        assert member.verdict is not None
        deciding[member.name] = deciding_p(member.spec, member.verdict)
    levels: dict[str, float] = {}
    for member in members:
        assert member.verdict is not None
        levels[member.name] = member_level(member.spec, member.verdict)
    raw = [
        _on_alpha_scale(_p_or_one(deciding[m.name]), m.spec.alpha, levels[m.name])
        for m in members
    ]
    adjusted = dict(zip([m.name for m in members], adjust(raw, method), strict=True))
    own = deciding[spec.name]
    p_adjusted = adjusted[spec.name]
    outcome = verdict.verdict
    if outcome == "pass" and (own is None or p_adjusted >= spec.alpha):
        outcome = "fail"
    return FamilyAdjustment(
        name=spec.family,
        correction=method,
        members=tuple(m.name for m in members),
        p_raw=None if own is None else own.p,
        test=None if own is None else own.test,
        p_adjusted=p_adjusted,
        m=len(members),
        without_p=tuple(m.name for m in members if deciding[m.name] is None),
        verdict=outcome,
        look_alpha=levels[spec.name] if verdict.sequential is not None else None,
    )
