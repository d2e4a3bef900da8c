"""The claim service: registers, evaluates and reports claims (``/claims``, ``/verdicts``).

Evaluation reads a snapshot (unit table, raw rows where needed, entities), computes
the verdict outside any write transaction (it may take seconds and must not hold the
SQLite write lock), then stores claim and verdict in one short transaction. A verdict
is a function of (spec, data): evaluating again on unchanged data returns the stored
verdict byte for byte. What depends on the moment (staleness, the family adjustment)
is overlaid when a verdict is served, never stored.

Evaluation runs in an `Evaluator`: the API passes its pool of worker processes
(`evaluation_pool`), which bounds how many run and for how long; a claim whose
estimated cost (`claims.cost`) exceeds that limit is refused before it runs, and
one stopped at the limit is answered `inconclusive` and not stored as a verdict.
Without one, claims are evaluated in the calling thread, unbounded.

Every read is of the claim's own experiment (its rows, the entities its rows name)
or of stored claims, hashes and states: the cost of a claim, and of the dashboard,
does not grow with the other experiments and entities of the store.

The store (`db.claims`) hands back domain objects; nothing here touches ORM rows.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Any, Protocol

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
from .db import experiments, results
from .db.engine import Database, begin_write
from .db.store_util import iso, utcnow
from .errors import Conflict, Invalid, NotFound
from .evaluation_pool import TimedOut
from .families import FamilyMember, family_adjustment

if TYPE_CHECKING:  # the evaluators (scipy, scikit-learn) load on the first evaluation
    from .claims import ClaimData
from .hashing import content_hash

CLAIM: TypeAdapter[ClaimSpec] = TypeAdapter(ClaimSpec)


@lru_cache(maxsize=4096)
def stored_verdict(body: str) -> Verdict:
    """A stored verdict body, parsed once per process (keyed by its bytes: a stored verdict
    never changes, and the parsed one is frozen). The dashboard reads a thousand."""
    return Verdict.model_validate_json(body)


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
        known = claim_store.experiment_entities(session, spec.experiment, kinds)
        state = claim_store.data_state(session, spec.experiment)
    data = ClaimData(experiment=experiment, table=table, rows=rows, entities=known)
    return Snapshot(data, table.data_hash, state)


class Evaluator(Protocol):
    """Where evaluations run: `evaluate` returns the Evaluation, or `TimedOut` when it was
    stopped at `time_limit_s` (None: no limit), and raises ClaimRefused as the evaluator."""

    @property
    def time_limit_s(self) -> float | None: ...

    def evaluate(self, spec: ClaimSpec, data: ClaimData) -> Any: ...


class InProcess:
    """Evaluation in the calling thread, without a limit (scripts, tests, benchmarks)."""

    time_limit_s: float | None = None

    def evaluate(self, spec: ClaimSpec, data: ClaimData) -> Evaluation:
        from .claims import evaluate_claim

        return evaluate_claim(spec, data)


IN_PROCESS = InProcess()


def _evaluate(spec: ClaimSpec, data: ClaimData, evaluator: Evaluator) -> Evaluation | TimedOut:
    from .claims import ClaimRefused
    from .claims.cost import estimate

    limit = evaluator.time_limit_s
    if limit is not None:
        cost = estimate(spec, data)
        if cost.seconds > limit:
            raise Invalid(
                f"the claim's estimated cost is {cost.seconds:,.0f} s ({cost.detail}), over "
                f"the time limit of {limit:g} s per claim (GATE_CLAIM_TIME_LIMIT_S): refused "
                "before it ran. Fewer draws (n_boot), a cheaper model (ridge, knn) or a "
                "leave_one_group_out cv bring it under the limit"
            )
    try:
        outcome: Evaluation | TimedOut = evaluator.evaluate(spec, data)
    except ClaimRefused as exc:
        raise Invalid(str(exc)) from exc
    return outcome


def timed_out(spec: ClaimSpec, data: ClaimData, limit_s: float) -> Evaluation:
    """The answer to an evaluation stopped at the time limit: inconclusive, saying so."""
    from .claims.base import Report
    from .claims.names import effective_unit

    report = Report(
        unit=effective_unit(spec, data.experiment),
        unit_exception=spec.unit_exception,
        scheme_exception=spec.scheme_exception,
        ci_level=1.0 - spec.alpha,
    )
    return report.build(
        "inconclusive",
        f"the evaluation was stopped at the time limit of {limit_s:g} s "
        "(GATE_CLAIM_TIME_LIMIT_S) before it finished: this is no verdict on the data and "
        "is not stored; post the claim again when the gate is less busy, or make it "
        "cheaper (fewer draws, a cheaper model)",
    )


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


def submit(
    database: Database, spec: ClaimSpec, evaluator: Evaluator = IN_PROCESS
) -> Verdict | Registration:
    """``POST /claims``: register a new version if the spec changed, then evaluate
    (unless ``preregister``). Nothing is stored when the claim is refused; a claim
    stopped at the time limit is registered without a verdict."""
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
        return evaluate(database, spec.name, evaluator)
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
    outcome = _evaluate(spec, snapshot.data, evaluator)
    evaluation = (
        timed_out(spec, snapshot.data, outcome.limit_s)
        if isinstance(outcome, TimedOut)
        else outcome
    )
    verdict = make_verdict(
        spec,
        evaluation,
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
        if not isinstance(outcome, TimedOut):  # a stopped evaluation is no data verdict
            _add_verdict(session, stored.id, verdict, snapshot)
        session.commit()
    return with_overlays(database, verdict, spec, snapshot.state)


def evaluate(database: Database, name: str, evaluator: Evaluator = IN_PROCESS) -> Verdict:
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
        verdict = stored_verdict(stored.body)
        return with_overlays(database, verdict, claim.spec, snapshot.state)
    outcome = _evaluate(claim.spec, snapshot.data, evaluator)
    evaluation = (
        timed_out(claim.spec, snapshot.data, outcome.limit_s)
        if isinstance(outcome, TimedOut)
        else outcome
    )
    verdict = make_verdict(
        claim.spec,
        evaluation,
        version=claim.version,
        spec_hash=claim.spec_hash,
        data_hash=snapshot.data_hash,
        preregistered=claim.preregistered,
    )
    if not isinstance(outcome, TimedOut):  # a stopped evaluation is no data verdict
        with database.session() as session:
            begin_write(session)
            _add_verdict(session, claim.id, verdict, snapshot)
            session.commit()
    return with_overlays(database, verdict, claim.spec, snapshot.state)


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


def _latest_all(database: Database) -> list[_Latest]:
    with database.session() as session:
        return _members(session, claim_store.latest_with_verdicts(session))


def _overlaid(latest: list[_Latest], member: _Latest, verdict: Verdict) -> Verdict:
    family = family_adjustment(latest, member.spec, verdict)
    if family is None and verdict.family is None and verdict.stale == member.stale:
        return verdict  # as stored (a copy of a thousand verdicts is most of a dashboard)
    return verdict.model_copy(update={"stale": member.stale, "family": family})


def with_overlays(database: Database, verdict: Verdict, spec: ClaimSpec, state: str) -> Verdict:
    """`verdict` (of `spec`, on data in the state `state`) plus what depends on the moment:
    staleness and the family adjustment. Reads the claim's own experiment's state and,
    when it has a family, that family's latest verdicts: nothing else of the store."""
    with database.session() as session:
        current = claim_store.data_states(session, [spec.experiment]).get(spec.experiment)
        family: list[_Latest] = []
        if spec.family is not None:
            family = _members(
                session, claim_store.latest_with_verdicts(session, family=spec.family)
            )
    member = _Latest(spec.name, spec, verdict, state != current)
    return _overlaid(family, member, verdict)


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
    if experiment is None:
        latest = _latest_all(database)
        shown = latest
    else:
        with database.session() as session:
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
    return [
        Current(m.name, m.spec, None if m.verdict is None else _overlaid(latest, m, m.verdict))
        for m in shown
    ]


def dashboard(database: Database) -> Dashboard:
    """``GET /verdicts``: the latest verdict of every claim, with a summary."""
    current = current_verdicts(database)
    verdicts = tuple(c.verdict for c in current if c.verdict is not None)
    counts = {key: 0 for key in ("pass", "fail", "inconclusive", "descriptive")}
    for verdict in verdicts:
        counts[verdict.verdict] += 1
    summary = DashboardSummary.model_validate(
        {
            **counts,
            "stale": sum(v.stale for v in verdicts),
            "unevaluated": tuple(c.name for c in current if c.verdict is None),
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
