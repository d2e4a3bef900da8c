"""Units needed: how many independent units (per key, for cluster, crossed and shared
schemes) a claim's design needs for 80% power at a stated effect.

From a verdict (its own scheme's standard error, `stats.units_needed`): an iid
correlation by Fisher's z (Pearson) or Bonett and Wright's (Spearman), an iid contrast
by the paired t with the verdict's difference sd; a correlation under a cluster, crossed
or shared scheme, where no formula holds, by simulation (`stats.design_simulation`: the
standard errors the evaluation simulated at other sizes of its design, in
``tests["design_simulation"]``, computed once per spec and data and so cached with the
verdict, read here at any effect); anything else by scaling its standard error with the
levels of its resampled keys. Before any data exist (`gate plan`) only
the iid formulas hold; a clustered, crossed or shared design then needs a pilot verdict.
Computed from the verdict's fields, so every reader (gate check, gate plan) says the same.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from gate_service.stats.design_simulation import SimulatedStandardErrors, levels_by_simulation
from gate_service.stats.units_needed import (
    UnitsNeeded,
    levels_from_standard_error,
    units_for_correlation,
    units_for_mean_difference,
)

POWER = 0.8
CORRELATION_KINDS = frozenset({"association", "beats_baseline", "best_of", "flatness"})


@dataclass(frozen=True)
class Plan:
    """Units needed at one effect, and how to say it."""

    needed: UnitsNeeded
    per_key: tuple[str, ...]  # the resampled keys, () for iid units
    now: int | None  # the units (iid) or levels per key the verdict has
    shared: bool = False  # one entity set in both roles: levels are entities

    def text(self) -> str:
        more = "more than " if self.needed.capped else ""
        count = f"{more}{self.needed.units:,}"
        if self.shared:
            what = f"{count} entities (each in both roles: {', '.join(self.per_key)})"
        elif self.per_key:
            what = f"{count} levels of each of {', '.join(self.per_key)}"
        else:
            what = f"{count} independent units"
        now = f" (now {self.now:,})" if self.now is not None else ""
        return (
            f"{POWER:.0%} power at an effect of {self.needed.effect:.3g} needs {what}{now}"
            f" [{self.needed.method}]"
        )


def _null(verdict: Mapping[str, Any], claim: Mapping[str, Any]) -> float:
    return (
        float(claim.get("margin", 0.0) or 0.0) if verdict.get("kind") == "beats_baseline" else 0.0
    )


def observed_effect(verdict: Mapping[str, Any], claim: Mapping[str, Any]) -> float | None:
    """|estimate - null| when it lies on the claimed side: the default stated effect."""
    estimate = verdict.get("estimate")
    if estimate is None or verdict.get("kind") in ("overdispersion", "variance_components"):
        return None
    gap = float(estimate) - _null(verdict, claim)
    direction = claim.get(
        "direction", "greater" if verdict.get("kind") == "beats_baseline" else None
    )
    if (direction in ("positive", "greater") and gap <= 0) or (
        direction in ("negative", "less") and gap >= 0
    ):
        return None  # the data show no effect on the claimed side: nothing to plan for
    return abs(gap) if abs(gap) > 1e-12 else None


def from_verdict(
    verdict: Mapping[str, Any], claim: Mapping[str, Any], effect: float | None = None
) -> Plan | None:
    """Units needed for the verdict's design at `effect` (default: the observed effect);
    None where the verdict has no mde or no standard error to scale."""
    power = verdict.get("power") or {}
    if power.get("mde") is None or verdict.get("kind") in ("overdispersion", "variance_components"):
        return None
    effect = effect if effect is not None else observed_effect(verdict, claim)
    if effect is None:
        return None
    alpha = float(claim.get("alpha", 0.05) or 0.05)
    bootstrap = verdict.get("bootstrap") or {}
    scheme = bootstrap.get("scheme", "iid")
    n_units = int(verdict.get("n_units") or 0)
    kind = verdict.get("kind")
    if scheme == "iid":
        metric = (verdict.get("metric") or {}).get("name", "")
        if kind == "association" and metric in ("pearson", "spearman") and effect < 1:
            needed = units_for_correlation(effect, metric=metric, alpha=alpha, power=POWER)
            return Plan(needed, (), n_units)
        se = power.get("standard_error")
        if kind == "contrast" and se and n_units >= 2:
            sd = float(se) * math.sqrt(n_units)
            return Plan(
                units_for_mean_difference(effect, sd, alpha=alpha, power=POWER), (), n_units
            )
    simulated = _simulated(verdict)
    if simulated is not None and effect < 1:
        keys = tuple(bootstrap.get("keys") or ())
        return Plan(
            levels_by_simulation(effect, simulated, alpha=alpha, power=POWER),
            keys,
            simulated.pilot_levels[0],
            shared=simulated.kind == "shared",
        )
    se = power.get("standard_error")
    levels = verdict.get("n_clusters") if scheme != "iid" else n_units
    if not se or not levels or int(levels) < 2:
        return None
    needed = levels_from_standard_error(effect, float(se), int(levels), alpha=alpha, power=POWER)
    keys = tuple(bootstrap.get("keys") or ()) if scheme != "iid" else ()
    return Plan(needed, keys, int(levels))


def _simulated(verdict: Mapping[str, Any]) -> SimulatedStandardErrors | None:
    """The verdict's simulated standard errors (``tests["design_simulation"]``), if any."""
    entry = (verdict.get("tests") or {}).get("design_simulation")
    if not isinstance(entry, Mapping):
        return None
    try:
        simulated = SimulatedStandardErrors(
            kind=str(entry["kind"]),
            pilot_levels=tuple(int(n) for n in entry["pilot_levels"]),
            levels=tuple(int(n) for n in entry["levels"]),
            standard_errors=tuple(float(se) for se in entry["standard_errors"]),
            bootstrap_errors=tuple(float(se) for se in entry["bootstrap_errors"]),
            draws=int(entry["draws"]),
        )
    except (KeyError, TypeError, ValueError):
        return None
    ok = len(simulated.levels) >= 2 and (
        len(simulated.levels) == len(simulated.standard_errors) == len(simulated.bootstrap_errors)
    )
    return simulated if ok and simulated.pilot_levels else None


class PlanRefused(ValueError):
    """The claim's design has no formula before data: what is needed instead."""


def before_data(claim: Mapping[str, Any], effect: float, *, sd: float | None = None) -> Plan:
    """Units needed for a claim's design before any data exist (the iid formulas)."""
    kind = claim.get("kind")
    alpha = float(claim.get("alpha", 0.05) or 0.05)
    scheme = (claim.get("bootstrap") or {}).get("scheme", "iid")
    if scheme != "iid":
        raise PlanRefused(
            f"bootstrap.scheme: a {scheme} design's units needed depend on how its keys' "
            "variance splits, which only data show; post a pilot and run gate plan --url URL "
            "to scale from its verdict"
        )
    if kind in CORRELATION_KINDS and kind != "flatness":
        metric = str(claim.get("metric", "spearman"))
        if kind == "association":
            return Plan(units_for_correlation(effect, metric=metric, alpha=alpha), (), None)
        raise PlanRefused(
            f"kind: {kind} compares fitted predictions with baselines; its units needed "
            "depend on the baselines' correlation with the claim, which only data show; post "
            "a pilot and run gate plan --url URL"
        )
    if kind == "contrast":
        if sd is None:
            raise PlanRefused(
                "--sd: a contrast's units needed depend on the sd of its paired differences; "
                "pass --sd (in outcome units)"
            )
        return Plan(units_for_mean_difference(effect, sd, alpha=alpha), (), None)
    raise PlanRefused(f"kind: {kind} has no units-needed formula (no minimum detectable effect)")
