"""Verdicts over time and by filter: ``GET /claims/{name}/verdicts`` and ``GET /verdicts``.

History is every stored evaluation of every version of one claim, newest first,
each as it was stored plus what depends on the moment: `stale` (its data state
against the current one of its experiment). The family adjustment is an
overlay of the latest verdicts only, so history entries carry the stored
`family` (null).

The dashboard is the latest verdict of every claim with the overlays of the moment
(`with_overlays`: staleness and the family adjustment, never stored), narrowed by
experiment, verdict and staleness; its summary counts what is returned.

A verdict stored before `experiment` and `hypothesis` were verdict fields
lacks them; both are filled from the claim version it evaluated.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache

from sqlalchemy.orm import Session

from schemas import ClaimSpec, Dashboard, DashboardSummary, Verdict
from schemas.verdicts import ControlStatus, VerdictName

from ..db import claims as claim_store
from ..db.engine import Database
from ..errors import NotFound
from .controls import apply_controls, control_names, status_of
from .families import FamilyMember, family_adjustment


@lru_cache(maxsize=4096)
def stored_verdict(body: str) -> Verdict:
    """A stored verdict body, parsed once per process (keyed by its bytes: a stored verdict
    never changes, and the parsed one is frozen). The dashboard reads a thousand."""
    return Verdict.model_validate_json(body)


@dataclass(frozen=True)
class _Latest(FamilyMember):
    """A claim's latest version with its latest verdict, and whether that went stale."""

    stale: bool = False


def _members(
    session: Session,
    entries: list[tuple[claim_store.StoredClaim, claim_store.StoredVerdict | None]],
) -> list[_Latest]:
    """Each claim with its latest verdict (parsed from the stored body) and whether that
    verdict's stored state differs from its experiment's current one."""
    states = claim_store.data_states(session, {c.experiment for c, v in entries if v is not None})
    out = []
    for claim, stored in entries:
        if stored is None:
            out.append(_Latest(claim.name, claim.spec, None))
            continue
        verdict = stored_verdict(stored.body)
        stale = stored.data_state != states.get(claim.experiment)
        out.append(_Latest(claim.name, claim.spec, verdict, stale))
    return out


def _control_statuses(
    session: Session, specs: Iterable[ClaimSpec], known: Sequence[_Latest]
) -> dict[str, ControlStatus]:
    """Where each positive control that `specs` name stands (`controls.status_of`), from
    `known` where it holds the control, else from the store; a control in a family is
    judged by its family-adjusted verdict."""
    wanted = {name for spec in specs for name in control_names(spec)}
    if not wanted:
        return {}
    found = {m.name: m for m in known if m.name in wanted}
    if missing := wanted - set(found):
        entries = claim_store.latest_with_verdicts(session, names=missing)
        found.update((m.name, m) for m in _members(session, entries))
    out = {}
    for name in sorted(wanted):
        member = found.get(name)
        if member is None or member.verdict is None:
            out[name] = status_of(name, registered=member is not None, verdict=None, stale=False)
            continue
        judged = member.verdict.verdict
        if member.spec.family is not None:
            family = claim_store.latest_with_verdicts(session, family=member.spec.family)
            adjusted = family_adjustment(_members(session, family), member.spec, member.verdict)
            judged = judged if adjusted is None else adjusted.verdict
        out[name] = status_of(name, registered=True, verdict=judged, stale=member.stale)
    return out


def _overlaid(
    latest: list[_Latest],
    member: _Latest,
    verdict: Verdict,
    controls: Mapping[str, ControlStatus],
) -> Verdict:
    family = family_adjustment(latest, member.spec, verdict)
    out = verdict  # as stored (a copy of a thousand verdicts is most of a dashboard)
    if family is not None or verdict.family is not None or verdict.stale != member.stale:
        out = verdict.model_copy(update={"stale": member.stale, "family": family})
    return apply_controls(out, member.spec, controls)


def with_overlays(database: Database, verdict: Verdict, spec: ClaimSpec, state: str) -> Verdict:
    """`verdict` (of `spec`, on data in the state `state`) plus what depends on the moment:
    staleness, the family adjustment and the positive controls. Reads the claim's own
    experiment's state and, when it has a family, that family's latest verdicts, and those
    of the controls it names: nothing else of the store."""
    with database.session() as session:
        current = claim_store.data_states(session, [spec.experiment]).get(spec.experiment)
        family: list[_Latest] = []
        if spec.family is not None:
            family = _members(
                session, claim_store.latest_with_verdicts(session, family=spec.family)
            )
        controls = _control_statuses(session, [spec], family)
    member = _Latest(spec.name, spec, verdict, state != current)
    return _overlaid(family, member, verdict, controls)


@dataclass(frozen=True)
class Current:
    """A claim's latest version and its latest verdict with the overlays (None: never
    evaluated)."""

    name: str
    spec: ClaimSpec
    verdict: Verdict | None


def current_verdicts(database: Database, experiment: str | None = None) -> list[Current]:
    """The latest version of every claim (of `experiment`, if given) with its latest
    verdict, overlaid, by name: one pass over the stored claims, verdicts and experiment
    states (nothing re-evaluated). With `experiment`, the other claims read are only the
    members of its claims' families."""
    with database.session() as session:
        if experiment is None:
            latest = _members(session, claim_store.latest_with_verdicts(session))
            shown = latest
        else:
            shown = _members(
                session, claim_store.latest_with_verdicts(session, experiment=experiment)
            )
            families = sorted({m.spec.family for m in shown if m.spec.family is not None})
            latest = list(shown)
            for family in families:
                entries = claim_store.latest_with_verdicts(session, family=family)
                latest.extend(
                    _members(session, [e for e in entries if e[0].experiment != experiment])
                )
        controls = _control_statuses(session, [m.spec for m in shown], latest)
    return [
        Current(
            m.name,
            m.spec,
            None if m.verdict is None else _overlaid(latest, m, m.verdict, controls),
        )
        for m in shown
    ]


def with_identity(verdict: Verdict, spec: ClaimSpec) -> Verdict:
    """`verdict` with its experiment and hypothesis, from `spec` where it lacks them."""
    if verdict.experiment is not None and verdict.hypothesis is not None:
        return verdict
    return verdict.model_copy(
        update={
            "experiment": verdict.experiment or spec.experiment,
            "hypothesis": spec.hypothesis if verdict.hypothesis is None else verdict.hypothesis,
        }
    )


def history(database: Database, name: str) -> list[Verdict]:
    """Every stored verdict of the claim `name`, newest first (NotFound if unregistered)."""
    with database.session() as session:
        if claim_store.latest(session, name) is None:
            raise NotFound(f"claim {name!r} is not registered")
        entries = claim_store.verdict_history(session, name)
        states = claim_store.data_states(session, {claim.experiment for claim, _ in entries})
    out = []
    for claim, stored in entries:
        verdict = with_identity(stored_verdict(stored.body), claim.spec)
        stale = stored.data_state != states.get(claim.experiment)
        out.append(verdict.model_copy(update={"stale": stale}))
    return out


def dashboard(
    database: Database,
    *,
    experiment: str | None = None,
    verdict: VerdictName | None = None,
    stale: bool | None = None,
) -> Dashboard:
    """The latest verdict of every claim that matches every given filter, and their counts.

    `unevaluated` lists the matching claims without a verdict; a `verdict` or `stale`
    filter matches no such claim, so it is then empty.
    """
    current = current_verdicts(database, experiment)
    kept = []
    for entry in current:
        if entry.verdict is None:
            continue
        item = with_identity(entry.verdict, entry.spec)
        if experiment is not None and item.experiment != experiment:
            continue
        if verdict is not None and item.verdict != verdict:
            continue
        if stale is not None and item.stale != stale:
            continue
        kept.append(item)
    unevaluated: tuple[str, ...] = ()
    if verdict is None and stale is None:
        unevaluated = tuple(
            entry.name
            for entry in current
            if entry.verdict is None and (experiment is None or entry.spec.experiment == experiment)
        )
    counts = {key: 0 for key in ("pass", "fail", "inconclusive", "descriptive", "interim")}
    for item in kept:
        counts[item.verdict] += 1
    summary = DashboardSummary.model_validate(
        {**counts, "stale": sum(v.stale for v in kept), "unevaluated": unevaluated}
    )
    return Dashboard(verdicts=tuple(kept), summary=summary)
