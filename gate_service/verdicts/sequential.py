"""Looks at growing data: the rule each evaluation of a claim is tested under (docs/sequential.md).

Every evaluation of a claim version on new data (a data_hash no earlier look of
that version had) is a look. The claim's evaluation is run at its own alpha
first; the look's rule then decides, from that and the looks before it:

- ``open_ended`` (neither `plan` nor `sequential`): look k is tested at
  alpha_k = 6 alpha / (pi^2 k^2), which sum to alpha over all k;
- ``single`` (``sequential: {looks: 1}``): today's single test at alpha, each time;
- ``planned`` (`plan` without `sequential`): ``interim`` until the plan is
  reached, then one test at alpha;
- ``group_sequential`` (``sequential: {looks: K}``): Lan-DeMets spending on the
  information fraction (units / planned units with a plan, else k / K);
  ``interim`` until a crossing or the last look, optional futility;
- ``anytime`` (``sequential: {method: anytime}``): the betting confidence
  sequence of the paired differences (outcomes in [0, 1]).

alpha is the claim's two-sided level: a directional claim's false-pass rate is
alpha / 2, and the spending is of that one-sided alpha / 2; the look's
decision is the claim's own rule at ``look_alpha`` = 2 x the boundary's
one-sided nominal level (its interval at 1 - look_alpha, its p < look_alpha).
Since look_alpha <= alpha, a claim that fails at alpha fails at the look's
level too: it is not evaluated again (its interval is shown at 1 - alpha, the
record says so); one that passes at alpha is evaluated again at look_alpha,
and that evaluation is the verdict. Once a look is final (a crossing,
futility, the last look, or the plan's single test) later data do not reopen
the claim: the decided verdict is carried, with the current data's figures.

The service calls `evaluate_look` once per evaluation (`claim_service`).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from scipy import stats

from schemas import Evaluation, Verdict
from schemas.claims import ClaimBase
from schemas.verdicts import SequentialLook

from ..stats.sequential import (
    Futility,
    GroupSequentialBoundaries,
    betting_confidence_sequence,
    group_sequential_boundaries,
    open_ended_alpha,
)

#: below this a look's alpha cannot be resolved by an interval of the claim (the
#: smallest alpha a spec may state): such a look cannot cross
MIN_LOOK_ALPHA = 1e-4
#: candidate means of the anytime confidence sequence
ANYTIME_GRID = 4_000
DECIDED = ("pass", "fail")


def rule_of(spec: ClaimBase) -> str:
    """The rule a claim's looks are tested under (module docstring)."""
    sequential = spec.sequential
    if sequential is None:
        return "open_ended" if spec.plan is None else "planned"
    if sequential.method == "anytime":
        return "anytime"
    return "single" if sequential.looks == 1 else "group_sequential"


@dataclass(frozen=True)
class _Look:
    """An earlier counted look: its record and data hash."""

    record: SequentialLook
    data_hash: str


def _looks(history: Sequence[Verdict]) -> list[_Look]:
    """The counted looks of one claim version, oldest first, one per data hash."""
    seen: dict[str, _Look] = {}
    for verdict in history:
        record = verdict.sequential
        if record is None or verdict.data_hash in seen or not record.counted:
            continue
        seen[verdict.data_hash] = _Look(record, verdict.data_hash)
    return sorted(seen.values(), key=lambda look: look.record.look)


def _level_counts(spec: ClaimBase, data: Any) -> dict[str, int] | None:
    """The levels of each of the plan's keys reached at this look (None without per_key)."""
    plan = spec.plan
    if plan is None or plan.per_key is None:
        return None
    from ..claims.frame import build_frame

    frame = build_frame(spec, data)
    return {key: len(set(frame.keys(key))) for key in plan.per_key}


def _units_seen(evaluation: Evaluation, levels: dict[str, int] | None) -> int:
    """The claim's own units at this look (pairs of a contrast), or the smallest level
    count of the plan's keys."""
    return evaluation.n_units if levels is None else min(levels.values())


def _fraction(spec: ClaimBase, units: int, levels: dict[str, int] | None) -> float | None:
    """units / planned units, or with per_key the smallest share of a key's planned levels
    reached; capped at 1 (None without a plan)."""
    plan = spec.plan
    if plan is None:
        return None
    if plan.units is not None:
        return min(units / plan.units, 1.0)
    assert plan.per_key is not None and levels is not None
    return min(1.0, *(levels[key] / target for key, target in plan.per_key.items()))


def _z(spec: ClaimBase, evaluation: Evaluation) -> float | None:
    """The look's z statistic on the claimed side, from its two-sided p (futility)."""
    decision = evaluation.decision_p
    p = evaluation.p_boot if decision is None or decision.test == "direction" else decision.p
    if p is None:
        return None
    z = float(stats.norm.isf(max(min(p, 1.0), 1e-300) / 2.0))
    return -z if decision is not None and decision.test == "direction" else z


@dataclass(frozen=True)
class _Rule:
    """What the look's rule says before the decision: its level and its record's fields."""

    look_alpha: float
    record: dict[str, Any]
    last: bool  # the last planned look (a non-crossing fails)


def _plan_rule(
    spec: ClaimBase, looks: list[_Look], units: int, levels: dict[str, int] | None = None
) -> _Rule:
    rule = rule_of(spec)
    k = len(looks) + 1
    fraction = _fraction(spec, units, levels)
    half = spec.alpha / 2.0
    base: dict[str, Any] = {
        "rule": rule,
        "look": k,
        "alpha": spec.alpha,
        "units_seen": units,
        "information_fraction": fraction,
    }
    if rule == "open_ended":
        level = 2.0 * open_ended_alpha(k, half)
        spent = sum(open_ended_alpha(j, half) for j in range(1, k + 1))
        return _Rule(
            level,
            {
                **base,
                "looks": None,
                "alpha_spent": spent,
                "boundary": float(stats.norm.isf(level / 2.0)),
                "prior_looks": tuple(float(x.record.units_seen) for x in looks),
                "note": f"open-ended look {k}: alpha_k = 6 alpha/(pi^2 k^2) = {level:.3g}",
            },
            last=False,
        )
    if rule == "single":
        return _Rule(
            spec.alpha,
            {
                **base,
                "look": 1,
                "looks": 1,
                "alpha_spent": half,
                "boundary": float(stats.norm.isf(half)),
                "note": "a single test on data declared complete (sequential: {looks: 1})",
            },
            last=True,
        )
    if rule == "planned":
        reached = fraction is not None and fraction >= 1.0
        return _Rule(
            spec.alpha if reached else 0.0,
            {
                **base,
                "looks": 1,
                "alpha_spent": half if reached else 0.0,
                "boundary": float(stats.norm.isf(half)) if reached else None,
                "note": "the plan is reached: its single test"
                if reached
                else "before the plan is reached: interim, nothing spent",
            },
            last=reached,
        )
    # group sequential
    sequential = spec.sequential
    assert sequential is not None and sequential.looks is not None
    planned = sequential.looks
    prior = [x.record.information_fraction or 0.0 for x in looks]
    t = fraction if fraction is not None else min(k / planned, 1.0)
    last = k >= planned or t >= 1.0
    if last:
        t = 1.0
    if prior and t <= prior[-1]:
        return _Rule(
            0.0,
            {
                **base,
                "look": len(looks),
                "looks": planned,
                "spending": sequential.spending,
                "alpha_spent": 0.0,
                "boundary": None,
                "information_fraction": t,
                "prior_looks": tuple(prior),
                "counted": False,
                "note": f"not a look: no more information than look {len(looks)} "
                f"(fraction {t:.3g}); interim",
            },
            last=False,
        )
    futility = (
        None
        if sequential.futility is None
        else Futility(sequential.futility.beta, sequential.futility.spending)
    )
    bounds = _boundaries(tuple([*prior, t]), half, sequential.spending, futility, last)
    nominal = float(bounds.nominal[-1])
    lower = None if bounds.lower is None else float(bounds.lower[-1])
    return _Rule(
        2.0 * nominal,
        {
            **base,
            "looks": planned,
            "spending": sequential.spending,
            "information_fraction": t,
            "alpha_spent": float(bounds.spent[-1]),
            "boundary": float(bounds.upper[-1]) if math.isfinite(bounds.upper[-1]) else None,
            "futility_boundary": lower if lower is not None and math.isfinite(lower) else None,
            "prior_looks": tuple(prior),
            "note": f"Lan-DeMets {sequential.spending} look {k} of {planned} at information "
            f"fraction {t:.3g}",
        },
        last=last,
    )


@lru_cache(maxsize=1024)
def _boundaries(
    fractions: tuple[float, ...],
    alpha: float,
    spending: str,
    futility: Futility | None,
    final: bool,
) -> GroupSequentialBoundaries:
    """The boundaries at these looks (cached: a claim's looks recompute the same ones)."""
    return group_sequential_boundaries(
        fractions, alpha=alpha, spending=spending, futility=futility, final=final
    )


def _with(
    evaluation: Evaluation,
    record: dict[str, Any],
    *,
    verdict: str | None = None,
    reason: str | None = None,
) -> Evaluation:
    update: dict[str, Any] = {"sequential": SequentialLook(**record)}
    if verdict is not None:
        update["verdict"] = verdict
        if verdict not in DECIDED:
            update["decision_p"] = None
    if reason is not None:
        update["reason"] = reason
    return evaluation.model_copy(update=update)


def _carried(evaluation: Evaluation, decided: _Look, units: int) -> Evaluation:
    """A decided claim on later data: its decision, with the current data's figures."""
    record = decided.record
    verdict = record.decision or "fail"
    return evaluation.model_copy(
        update={
            "verdict": verdict,
            "decision_p": evaluation.decision_p if verdict == evaluation.verdict else None,
            "reason": f"final at look {record.look} ({verdict}, data "
            f"{decided.data_hash[:19]}); later data do not reopen a decided claim (post a "
            f"new version to test again); on the {units} units now: {evaluation.reason}",
            "sequential": record.model_copy(
                update={"units_seen": units, "counted": False, "note": "carried: " + record.note}
            ),
        }
    )


def evaluate_look(
    spec: ClaimBase,
    data: Any,
    history: Sequence[Verdict],
    data_hash: str,
    evaluate: Callable[[ClaimBase], Any],
) -> Any:
    """The evaluation of `spec` on `data` (hash `data_hash`) as a look after the stored
    verdicts `history` of the same claim version (any order), run by `evaluate` (which
    returns an Evaluation, or anything else, e.g. a time-out, passed through)."""
    first = evaluate(spec)
    if not isinstance(first, Evaluation) or first.verdict not in DECIDED:
        return first  # inconclusive, descriptive, or stopped: no look, nothing spent
    looks = _looks(history)
    rule = rule_of(spec)
    same = [x for x in looks if x.data_hash == data_hash]
    if same:  # the same data again: the same look, never a new one
        looks = [x for x in looks if x.record.look < same[0].record.look]
    decided = [x for x in looks if x.record.final]
    levels = _level_counts(spec, data)
    units = _units_seen(first, levels)
    if decided and rule != "single":
        return _carried(first, decided[0], units)
    if rule == "anytime":
        return _anytime(spec, data, first, looks)
    plan = _plan_rule(spec, looks, units, levels)
    record = dict(plan.record)
    level = plan.look_alpha
    outcome: Any = first
    uncrossable = level < MIN_LOOK_ALPHA
    if uncrossable:
        record["look_alpha"] = 0.0
        if level > 0.0:
            record["note"] += (
                f"; its level {level:.2g} is below {MIN_LOOK_ALPHA:g}, which no interval "
                "of the claim resolves: it cannot cross"
            )
    else:
        record["look_alpha"] = level
        if level < spec.alpha and first.verdict == "pass":
            outcome = evaluate(spec.model_copy(update={"alpha": level}))
            if not isinstance(outcome, Evaluation):
                return outcome
    crossed = not uncrossable and outcome.verdict == "pass"
    futile = False
    lower = record.get("futility_boundary")
    counted = record.get("counted", True)
    if not crossed and lower is not None and not plan.last and counted:
        z = _z(spec, outcome)
        futile = z is not None and z <= lower
    final = crossed or futile or plan.last
    record["final"] = final and rule != "open_ended" or crossed
    verdict = "fail" if uncrossable else outcome.verdict
    if record["final"]:
        record["decided_at_look"] = record["look"]
        record["decision"] = "pass" if crossed else "fail"
    note = record["note"]
    if crossed:  # the rule is on the record (`sequential`); the reason is the kind's own
        return _with(outcome, record)
    if futile:
        return _with(
            outcome,
            record,
            verdict="fail",
            reason=f"futility: z {_z(spec, outcome):+.2f} <= {lower:+.2f} ({note}); "
            f"{outcome.reason}",
        )
    if rule in ("group_sequential", "planned") and not plan.last:
        return _with(
            outcome, record, verdict="interim", reason=f"interim ({note}): {outcome.reason}"
        )
    reason = f"{note}: {outcome.reason}" if uncrossable else None
    return _with(outcome, record, verdict=verdict, reason=reason)


# ---------------------------------------------------------------- anytime


def _prefix_digest(names: Sequence[str]) -> str:
    return hashlib.sha256("\n".join(names).encode()).hexdigest()[:16]


def _anytime(spec: ClaimBase, data: Any, first: Evaluation, looks: list[_Look]) -> Evaluation:
    from ..claims.base import ClaimRefused
    from ..claims.contrast import paired_differences

    d, names = paired_differences(spec, data)  # type: ignore[arg-type]  # anytime: contrasts
    if d.size and (float(np.min(d)) < -1.0 or float(np.max(d)) > 1.0):
        raise ClaimRefused(
            "sequential.method: anytime needs outcomes in [0, 1] (paired differences in "
            f"[-1, 1]); they range over [{float(np.min(d)):+.3g}, {float(np.max(d)):+.3g}]"
        )
    k = len(looks) + 1
    cs = betting_confidence_sequence((d + 1.0) / 2.0, alpha=spec.alpha, grid=ANYTIME_GRID)
    low, high = 2.0 * float(cs.lower[-1]) - 1.0, 2.0 * float(cs.upper[-1]) - 1.0
    direction = getattr(spec, "direction", "nonzero")
    holds = {"greater": low > 0.0, "less": high < 0.0, "nonzero": low > 0.0 or high < 0.0}
    crossed = holds[direction]
    wrong = {"greater": high < 0.0, "less": low > 0.0, "nonzero": False}[direction]
    warnings = list(first.warnings)
    if looks:
        previous = looks[-1].record
        prefix = _prefix_digest(names[: previous.units_seen])
        if previous.order_digest != prefix:
            warnings.append(
                "sequential: the units of this look do not extend the previous look's in "
                "the unit table's order; the anytime guarantee assumes that they do"
            )
    record: dict[str, Any] = {
        "rule": "anytime",
        "look": k,
        "looks": None,
        "information_fraction": None,
        "alpha": spec.alpha,
        "alpha_spent": spec.alpha / 2.0,
        "look_alpha": spec.alpha,
        "boundary": None,
        "units_seen": int(d.size),
        "final": crossed or wrong,
        "decided_at_look": k if crossed or wrong else None,
        "decision": ("pass" if crossed else "fail") if crossed or wrong else None,
        "order_digest": _prefix_digest(names),
        "note": f"betting confidence sequence at look {k}",
    }
    head = (
        f"mean paired difference {float(np.mean(d)):+.3f}, {100 * (1 - spec.alpha):g}% "
        f"anytime-valid confidence sequence [{low:+.3f}, {high:+.3f}]"
    )
    tests = {
        **first.tests,
        "anytime": {"ci": [low, high], "n": int(d.size), "method": "betting, hedged capital"},
    }
    if crossed:
        verdict, reason = "pass", f"{head} excludes 0 on the claimed side"
    elif wrong:
        verdict, reason = "fail", f"{head} lies wholly on the other side of 0"
    else:
        verdict, reason = "fail", f"{head} does not exclude 0 on the claimed side (yet)"
    return first.model_copy(
        update={
            "verdict": verdict,
            "reason": reason,
            "ci": (low, high),
            "tests": tests,
            "warnings": tuple(warnings),
            "decision_p": first.decision_p if verdict in DECIDED else None,
            "sequential": SequentialLook(**record),
        }
    )
