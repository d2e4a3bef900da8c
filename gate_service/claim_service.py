"""The claim service: registers, evaluates and reports claims (``/claims``, ``/verdicts``).

Evaluation reads a snapshot (unit table, raw rows where needed, entities), computes
the verdict outside any write transaction (it may take seconds and must not hold the
SQLite write lock), then stores claim and verdict in one short transaction. A verdict
is a function of (spec, data): evaluating again on unchanged data returns the stored
verdict byte for byte. What depends on the moment (staleness, the family adjustment)
is overlaid when a verdict is served, never stored.

The store (`db.claims`) hands back domain objects; nothing here touches ORM rows.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from pydantic import TypeAdapter
from sqlalchemy.orm import Session

from schemas import (
    ClaimInfo,
    ClaimSpec,
    Dashboard,
    DashboardSummary,
    Evaluation,
    ExperimentSpec,
    Registration,
    Verdict,
)

from . import __version__
from .db import claims as claim_store
from .db import entities, experiments, results
from .db.engine import Database, begin_write
from .db.store_util import iso, utcnow
from .errors import Conflict, Invalid, NotFound
from .families import FamilyMember, family_adjustment

if TYPE_CHECKING:  # the evaluators (scipy, scikit-learn) load on the first evaluation
    from .claims import ClaimData
from .hashing import content_hash

CLAIM: TypeAdapter[ClaimSpec] = TypeAdapter(ClaimSpec)


def claim_hash(spec: ClaimSpec) -> str:
    """The identity of a claim's content; ``preregister`` is an action, not content."""
    body = spec.model_dump(mode="json", exclude={"preregister"})
    return content_hash(body)


@dataclass(frozen=True)
class Snapshot:
    """What one evaluation reads: the data, its hash, and the state staleness compares."""

    data: ClaimData
    data_hash: str
    state: str


def _snapshot(database: Database, spec: ClaimSpec) -> Snapshot:
    from .claims import ClaimData, RawRow, needs_rows

    with database.session() as session:
        experiment = claim_store.experiment_spec(session, spec.experiment)
        table = results.unit_table(session, spec.experiment)
        rows = None
        if needs_rows(spec):
            rows = tuple(
                RawRow(
                    unit=r.unit, replicate=r.replicate, measures=r.measures, covariates=r.covariates
                )
                for r in results.iter_rows(session, spec.experiment)
            )
        kinds = set(experiment.entities.values())
        known = {kind: entities.attributes_by_name(session, kind) for kind in sorted(kinds)}
        state = claim_store.data_state(session, spec.experiment, kinds)
    data = ClaimData(experiment=experiment, table=table, rows=rows, entities=known)
    return Snapshot(data, table.data_hash, state)


def _evaluate(spec: ClaimSpec, data: ClaimData) -> Evaluation:
    from .claims import ClaimRefused, evaluate_claim

    try:
        return evaluate_claim(spec, data)
    except ClaimRefused as exc:
        raise Invalid(str(exc)) from exc


def make_verdict(
    spec: ClaimSpec,
    evaluation: Evaluation,
    *,
    version: int,
    spec_hash: str,
    data_hash: str,
    preregistered: bool,
) -> Verdict:
    """The Verdict of one evaluation: every evaluated field as it is, plus identity and
    provenance (no field of the evaluation is named here)."""
    return Verdict(
        claim=spec.name,
        claim_version=version,
        kind=spec.kind,
        experiment=spec.experiment,
        hypothesis=spec.hypothesis,
        **dict(evaluation),
        expect=spec.expect,
        spec_hash=spec_hash,
        data_hash=data_hash,
        gate_version=__version__,
        evaluated_at=iso(utcnow()),
        preregistered=preregistered,
        stale=False,
    )


def _add_verdict(session: Session, claim_id: int, verdict: Verdict, snapshot: Snapshot) -> None:
    body = verdict.model_dump_json()  # the bytes every later read serves
    claim_store.add_verdict(session, claim_id, body, snapshot.data_hash, snapshot.state, utcnow())


def submit(database: Database, spec: ClaimSpec) -> Verdict | Registration:
    """``POST /claims``: register a new version if the spec changed, then evaluate
    (unless ``preregister``). Nothing is stored when the claim is refused."""
    from .claims import ClaimRefused, validate_against_experiment

    digest = claim_hash(spec)
    with database.session() as session:
        experiment: ExperimentSpec = claim_store.experiment_spec(session, spec.experiment)
        n_rows = experiments.get(session, spec.experiment).n_rows
        current = claim_store.latest(session, spec.name)
    try:
        validate_against_experiment(spec, experiment)
    except ClaimRefused as exc:
        raise Invalid(str(exc)) from exc
    if current is not None and current.spec_hash == digest:
        # the same claim again: a preregistered one waits for data, anything else is judged
        if spec.preregister and not n_rows:
            return Registration(
                claim=current.name,
                claim_version=current.version,
                preregistered=current.preregistered,
                status="unchanged",
            )
        return evaluate(database, spec.name)
    if spec.preregister and n_rows:
        raise Invalid(
            f"preregister: experiment {spec.experiment!r} already holds {n_rows} rows; a claim "
            "can only be preregistered before any of its data exist"
        )
    if spec.preregister:
        with database.session() as session:
            stored = claim_store.store(
                session, spec, spec_hash=digest, preregistered=True, now=utcnow()
            )
            session.commit()
        return Registration(claim=stored.name, claim_version=stored.version, preregistered=True)
    snapshot = _snapshot(database, spec)
    version = (current.version + 1) if current else 1
    verdict = make_verdict(
        spec,
        _evaluate(spec, snapshot.data),
        version=version,
        spec_hash=digest,
        data_hash=snapshot.data_hash,
        preregistered=False,
    )
    with database.session() as session:
        stored = claim_store.store(
            session, spec, spec_hash=digest, preregistered=False, now=utcnow()
        )
        if stored.version != version:  # another writer registered a version meanwhile
            session.rollback()
            raise Conflict(f"claim {spec.name!r} changed while it was evaluated; post it again")
        _add_verdict(session, stored.id, verdict, snapshot)
        session.commit()
    return with_overlays(database, verdict)


def evaluate(database: Database, name: str) -> Verdict:
    """``POST /claims/{name}/evaluate``: the latest version on the current data."""
    with database.session() as session:
        claim = claim_store.latest(session, name)
        if claim is None:
            raise NotFound(f"claim {name!r} is not registered")
        stored = claim_store.latest_verdict(session, claim.id)
    snapshot = _snapshot(database, claim.spec)
    if stored is not None and (stored.data_hash, stored.data_state) == (
        snapshot.data_hash,
        snapshot.state,
    ):
        return with_overlays(database, Verdict.model_validate_json(stored.body))
    verdict = make_verdict(
        claim.spec,
        _evaluate(claim.spec, snapshot.data),
        version=claim.version,
        spec_hash=claim.spec_hash,
        data_hash=snapshot.data_hash,
        preregistered=claim.preregistered,
    )
    with database.session() as session:
        begin_write(session)
        _add_verdict(session, claim.id, verdict, snapshot)
        session.commit()
    return with_overlays(database, verdict)


@dataclass(frozen=True)
class _Latest(FamilyMember):
    """A claim's latest version with its latest verdict, and whether that went stale."""

    stale: bool = False


def _latest_all(database: Database) -> list[_Latest]:
    out = []
    with database.session() as session:
        states: dict[str, str] = {}
        for claim in claim_store.latest_versions(session):
            stored = claim_store.latest_verdict(session, claim.id)
            if stored is None:
                out.append(_Latest(claim.name, claim.spec, None))
                continue
            if claim.experiment not in states:
                experiment = claim_store.experiment_spec(session, claim.experiment)
                kinds = set(experiment.entities.values())
                states[claim.experiment] = claim_store.data_state(session, claim.experiment, kinds)
            verdict = Verdict.model_validate_json(stored.body)
            stale = stored.data_state != states[claim.experiment]
            out.append(_Latest(claim.name, claim.spec, verdict, stale))
    return out


def _overlaid(latest: list[_Latest], member: _Latest, verdict: Verdict) -> Verdict:
    family = family_adjustment(latest, member.spec, verdict)
    return verdict.model_copy(update={"stale": member.stale, "family": family})


def with_overlays(database: Database, verdict: Verdict) -> Verdict:
    """The stored verdict plus what depends on the moment: staleness and family adjustment."""
    latest = _latest_all(database)
    member = next((m for m in latest if m.name == verdict.claim), None)
    if member is None:
        return verdict.model_copy(update={"stale": False, "family": None})
    return _overlaid(latest, member, verdict)


def dashboard(database: Database) -> Dashboard:
    """``GET /verdicts``: the latest verdict of every claim, with a summary."""
    latest = _latest_all(database)
    verdicts = tuple(_overlaid(latest, m, m.verdict) for m in latest if m.verdict is not None)
    counts = {key: 0 for key in ("pass", "fail", "inconclusive", "descriptive")}
    for verdict in verdicts:
        counts[verdict.verdict] += 1
    summary = DashboardSummary.model_validate(
        {
            **counts,
            "stale": sum(v.stale for v in verdicts),
            "unevaluated": tuple(m.name for m in latest if m.verdict is None),
        }
    )
    return Dashboard(verdicts=verdicts, summary=summary)


def _claim_info(claim: claim_store.StoredClaim) -> ClaimInfo:
    return ClaimInfo(
        name=claim.name,
        version=claim.version,
        kind=claim.kind,
        experiment=claim.experiment,
        spec=claim.spec,
        spec_hash=claim.spec_hash,
        preregistered=claim.preregistered,
        created_at=iso(claim.created_at),
    )


def list_claims(database: Database) -> list[ClaimInfo]:
    """``GET /claims``: the latest version of every claim, by name."""
    with database.session() as session:
        return [_claim_info(c) for c in claim_store.latest_versions(session)]


def get_claim(database: Database, name: str) -> ClaimInfo:
    """``GET /claims/{name}``: the latest version of one claim."""
    with database.session() as session:
        claim = claim_store.latest(session, name)
    if claim is None:
        raise NotFound(f"claim {name!r} is not registered")
    return _claim_info(claim)
