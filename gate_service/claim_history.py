"""Verdicts over time and by filter: ``GET /claims/{name}/verdicts`` and ``GET /verdicts``.

History is every stored evaluation of every version of one claim, newest first,
each as it was stored plus what depends on the moment: `stale` (its data state
against the current one of its experiment). The family adjustment is an
overlay of the latest verdicts only, so history entries carry the stored
`family` (null).

The filtered dashboard is `claim_service.dashboard` narrowed by experiment,
verdict and staleness; its summary counts what is returned.

A verdict stored before `experiment` and `hypothesis` were verdict fields
lacks them; both are filled from the claim version it evaluated.
"""

from __future__ import annotations

from schemas import ClaimSpec, Dashboard, DashboardSummary, Verdict
from schemas.verdicts import VerdictName

from . import claim_service
from .db import claims as claim_store
from .db.engine import Database
from .errors import NotFound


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
        verdict = with_identity(claim_service.stored_verdict(stored.body), claim.spec)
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
    current = claim_service.current_verdicts(database, experiment)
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
