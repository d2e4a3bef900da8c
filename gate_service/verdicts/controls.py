"""The positive-control precondition (paper 4.6, DESIGN §5): a negative carries weight
only if the assay could have detected the effect.

A claim may declare ``requires: [{control: <claim name>}]``. Until each named control's
latest verdict on current data is ``pass``, a ``fail`` of the claim reads
``inconclusive``, with the reason "the assay's positive control <name> has not passed
(its verdict: ...)"; a pass (or anything else) is unaffected. Like staleness and the
family adjustment this depends on the moment (the control's data may change after the
claim was evaluated), so it is an overlay applied when a verdict is served, after the
evaluation and the family adjustment, and never stored: `apply_controls` here, fed by the
claim service with each control's latest verdict (`status_of`).

A control that is itself a family member is judged by its family-adjusted verdict. Its
own controls are not consulted: they only ever turn a fail into an inconclusive, and
either way the control has not passed.
"""

from __future__ import annotations

from collections.abc import Mapping

from schemas import ClaimSpec, Verdict
from schemas.claims import ControlRequirement
from schemas.verdicts import ControlPrecondition, ControlStatus, VerdictName

__all__ = ["apply_controls", "as_evaluated", "control_names", "status_of"]


def control_names(spec: ClaimSpec) -> tuple[str, ...]:
    """The claims `spec` names as its positive controls, in the order it names them."""
    return tuple(r.control for r in spec.requires if isinstance(r, ControlRequirement))


def status_of(
    name: str, *, registered: bool, verdict: VerdictName | None, stale: bool
) -> ControlStatus:
    """Where the control `name` stands: its latest verdict (None: never evaluated, or not
    `registered`) and whether that verdict's data have changed since (`stale`)."""
    if not registered:
        return ControlStatus(
            claim=name, verdict=None, passed=False, status="none: not registered"
        )
    if verdict is None:
        return ControlStatus(
            claim=name, verdict=None, passed=False, status="none: never evaluated"
        )
    status = f"{verdict}, on data that have changed since" if stale else verdict
    return ControlStatus(
        claim=name,
        verdict=verdict,
        stale=stale,
        passed=verdict == "pass" and not stale,
        status=status,
    )


def _reason(unmet: list[ControlStatus], evaluated: str) -> str:
    if len(unmet) == 1:
        head = (
            f"the assay's positive control {unmet[0].claim} has not passed "
            f"(its verdict: {unmet[0].status})"
        )
    else:
        names = ", ".join(c.claim for c in unmet)
        verdicts = "; ".join(f"{c.claim}: {c.status}" for c in unmet)
        head = f"the assay's positive controls {names} have not passed (their verdicts: {verdicts})"
    return f"{head}, so this fail is no evidence against the claim; as evaluated: {evaluated}"


def apply_controls(
    verdict: Verdict, spec: ClaimSpec, controls: Mapping[str, ControlStatus]
) -> Verdict:
    """`verdict` of `spec` with its controls' precondition (`controls`: by name, every one
    `spec` names). Unchanged for a claim that names none; otherwise it carries `control`,
    and a fail (its own, or its family-adjusted one) reads inconclusive while any control
    has not passed."""
    names = control_names(spec)
    if not names:
        return verdict
    statuses = tuple(controls[name] for name in names)
    unmet = [c for c in statuses if not c.passed]
    own = as_evaluated(verdict)
    precondition = ControlPrecondition(
        controls=statuses, met=not unmet, verdict=own.verdict, reason=own.reason
    )
    update: dict[str, object] = {"control": precondition}
    if unmet and own.verdict == "fail":
        update["verdict"] = "inconclusive"
        update["reason"] = _reason(unmet, own.reason)
    family = verdict.family
    if unmet and family is not None and family.verdict == "fail":
        update["family"] = family.model_copy(update={"verdict": "inconclusive"})
    return verdict.model_copy(update=update)


def as_evaluated(verdict: Verdict) -> Verdict:
    """`verdict` as its evaluation gave it: the control precondition taken off."""
    control = verdict.control
    if control is None:
        return verdict
    return verdict.model_copy(
        update={"verdict": control.verdict, "reason": control.reason, "control": None}
    )
