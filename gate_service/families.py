"""Multiplicity corrections for a family of claims: Holm (FWER) and Benjamini–Hochberg (FDR).

`holm`, `benjamini_hochberg` and `adjust` are pure functions over raw p-values, in
the order given; results are capped at 1 and monotone in the way each procedure
defines (step-down for Holm, step-up for BH). `family_adjustment` applies them to
the latest verdicts of a family's claims (the claim service's overlay).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from schemas import ClaimSpec, Verdict
from schemas.verdicts import FamilyAdjustment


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


def primary_p(verdict: Verdict) -> float | None:
    """The p-value a family adjusts: the bootstrap p, else the overdispersion or ANOVA p."""
    if verdict.p_boot is not None:
        return verdict.p_boot
    for test in ("overdispersion", "anova"):
        entry = verdict.tests.get(test)
        if isinstance(entry, dict) and isinstance(entry.get("p"), int | float):
            return float(entry["p"])
    return None


def family_adjustment(
    claims: Sequence[FamilyMember], spec: ClaimSpec, verdict: Verdict
) -> FamilyAdjustment | None:
    """`verdict` of the claim `spec` adjusted within its family (None outside any family).

    The family is every claim in `claims` with a verdict and the same `family`, plus
    this one; a pass whose adjusted p is not below alpha becomes a fail.
    """
    if spec.family is None:
        return None
    method: Literal["holm", "bh"] = spec.family_correction or "holm"
    members = [m for m in claims if m.verdict is not None and m.spec.family == spec.family]
    if not any(m.name == spec.name for m in members):
        members.append(FamilyMember(spec.name, spec, verdict))
    members.sort(key=lambda m: m.name)
    with_p = [m for m in members if m.verdict is not None and primary_p(m.verdict) is not None]
    raw = [primary_p(m.verdict) for m in with_p if m.verdict is not None]
    adjusted = dict(
        zip(
            [m.name for m in with_p],
            adjust([p for p in raw if p is not None], method),
            strict=True,
        )
    )
    p_adjusted = adjusted.get(spec.name)
    outcome = verdict.verdict
    if outcome == "pass" and (p_adjusted is None or p_adjusted >= spec.alpha):
        outcome = "fail"
    return FamilyAdjustment(
        name=spec.family,
        correction=method,
        members=tuple(m.name for m in members),
        p_raw=primary_p(verdict),
        p_adjusted=p_adjusted,
        verdict=outcome,
    )
