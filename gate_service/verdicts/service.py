"""The claim service: registers and evaluates claims (``/claims``); `board` reports them.

Evaluation reads a snapshot (unit table, raw rows where needed, entities), computes
the verdict outside any write transaction (it may take seconds and must not hold the
SQLite write lock), then stores claim and verdict in one short transaction. A verdict
is a function of (spec, data): evaluating again on unchanged data returns the stored
verdict byte for byte. What depends on the moment (staleness, the family adjustment)
is overlaid when a verdict is served, never stored.

Evaluation runs in an `Evaluator`: the API passes its pool of worker processes
(`pool`), which bounds how many run and for how long; a claim whose
estimated cost (`claims.cost`) exceeds that limit is refused before it runs, and
one stopped at the limit is answered `inconclusive` and not stored as a verdict.
Without one, claims are evaluated in the calling thread, unbounded.

Every read is of the claim's own experiment (its rows, the entities its rows name)
or of stored claims, hashes and states: the cost of a claim, and of the dashboard,
does not grow with the other experiments and entities of the store.

The store (`db.claims`) hands back domain objects; nothing here touches ORM rows.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from pydantic import TypeAdapter
from sqlalchemy.orm import Session

from schemas import (
    ClaimInfo,
    ClaimSpec,
    Evaluation,
    ExperimentSpec,
    Registration,
    Verdict,
)

from .. import __version__
from ..db import claims as claim_store
from ..db import experiments, results
from ..db.engine import Database, begin_write
from ..db.store_util import iso, utcnow
from ..errors import Conflict, Invalid, NotFound
from . import board
from .pool import Job, T, TimedOut, evaluation, recorded_bootstraps

if TYPE_CHECKING:  # the evaluators (scipy, scikit-learn) load on the first evaluation
    from ..claims import ClaimData
    from ..stats import BootstrapResult
from ..hashing import content_hash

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


def read_snapshot(database: Database, spec: ClaimSpec) -> Snapshot:
    """What an evaluation of `spec` reads now: its experiment's unit table (and raw rows
    where the claim needs them), the entities its rows name, and the data state."""
    from ..claims import ClaimData, RawRow, needs_rows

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
    """Where evaluations run: `run` returns ``job(spec, data)`` (a `pool` job such as
    `pool.evaluation`), or `TimedOut` when it was stopped at `time_limit_s` (None: no
    limit), and raises ClaimRefused as the evaluator."""

    @property
    def time_limit_s(self) -> float | None: ...

    def run(
        self, job: Job[T], spec: ClaimSpec, data: ClaimData, budget_s: float | None = None
    ) -> T | TimedOut:
        """``budget_s``: what is left of the limit once the data were read."""
        ...


class InProcess:
    """Evaluation in the calling thread, without a limit (scripts, tests, benchmarks)."""

    time_limit_s: float | None = None

    def run(
        self, job: Job[T], spec: ClaimSpec, data: ClaimData, budget_s: float | None = None
    ) -> T:
        return job(spec, data)


IN_PROCESS = InProcess()


def _timed_snapshot(
    database: Database, spec: ClaimSpec, evaluator: Evaluator
) -> tuple[Snapshot, float | None]:
    """The claim's data, and the seconds its read left of the time limit (None: no limit).

    The limit bounds the whole evaluation: reading and collapsing the rows count (423,500
    rows took 56 s of a cheap claim's time, outside the limit). A read is not interrupted
    midway, so one that alone passes the limit is stopped once it returns.
    """
    started = time.monotonic()
    snapshot = read_snapshot(database, spec)
    limit = evaluator.time_limit_s
    return snapshot, None if limit is None else limit - (time.monotonic() - started)


def _run(
    job: Job[T],
    spec: ClaimSpec,
    data: ClaimData,
    evaluator: Evaluator,
    budget_s: float | None = None,
) -> T | TimedOut:
    """``job(spec, data)`` in `evaluator`: refused (Invalid) when the claim's estimated
    cost exceeds the evaluator's time limit, and when the evaluator refuses the claim;
    `TimedOut` when reading the data already used up `budget_s`."""
    from ..claims import ClaimRefused
    from ..claims.cost import estimate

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
        if budget_s is not None and budget_s <= 0:
            return TimedOut(limit)
    try:
        if budget_s is None:
            return evaluator.run(job, spec, data)
        return evaluator.run(job, spec, data, budget_s)
    except ClaimRefused as exc:
        raise Invalid(str(exc)) from exc


def _evaluate(
    spec: ClaimSpec, data: ClaimData, evaluator: Evaluator, budget_s: float | None = None
) -> Evaluation | TimedOut:
    outcome: Evaluation | TimedOut = _run(evaluation, spec, data, evaluator, budget_s)
    return outcome


def replay_bootstraps(
    spec: ClaimSpec, data: ClaimData, evaluator: Evaluator = IN_PROCESS
) -> list[tuple[str, BootstrapResult]] | TimedOut:
    """``(what, result)`` of every bootstrap one evaluation of `spec` on `data` runs, each
    with its draws (a verdict stores none; the evaluation is deterministic, so these are
    the draws behind the verdict of the same spec and data): the bootstrap histogram's.

    It runs as a claim does, in `evaluator` (the API's pool: off the request threads,
    under its time limit; `TimedOut` past it) and refused alike (Invalid: over the time
    limit by its estimated cost, or refused by the evaluator). `data` is
    `read_snapshot`'s.
    """
    recorded: list[tuple[str, BootstrapResult]] | TimedOut = _run(
        recorded_bootstraps, spec, data, evaluator
    )
    return recorded


def _evaluate_look(
    spec: ClaimSpec,
    snapshot: Snapshot,
    looks: Sequence[Verdict],
    evaluator: Evaluator,
    budget_s: float | None = None,
) -> Evaluation | TimedOut:
    """The evaluation as a look after the version's stored verdicts `looks`
    (`verdicts.sequential`: the level each look is tested at)."""
    from .sequential import evaluate_look

    outcome: Evaluation | TimedOut = evaluate_look(
        spec,
        snapshot.data,
        looks,
        snapshot.data_hash,
        lambda at: _evaluate(at, snapshot.data, evaluator, budget_s),  # type: ignore[arg-type]
    )
    return outcome


def timed_out(spec: ClaimSpec, data: ClaimData, limit_s: float) -> Evaluation:
    """The answer to an evaluation stopped at the time limit: inconclusive, saying so."""
    from ..claims.base import Report
    from ..claims.names import effective_unit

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
    from ..claims import ClaimRefused, validate_against_experiment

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
    snapshot, budget_s = _timed_snapshot(database, spec, evaluator)
    version = (current.version + 1) if current else 1
    outcome = _evaluate_look(spec, snapshot, (), evaluator, budget_s)  # a new version: its first look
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
    return board.with_overlays(database, verdict, spec, snapshot.state)


def evaluate(database: Database, name: str, evaluator: Evaluator = IN_PROCESS) -> Verdict:
    """``POST /claims/{name}/evaluate``: the latest version on the current data."""
    with database.session() as session:
        claim = claim_store.latest(session, name)
        if claim is None:
            raise NotFound(f"claim {name!r} is not registered")
        stored = claim_store.latest_verdict(session, claim.id)
        looks = [
            board.stored_verdict(v.body)
            for c, v in claim_store.verdict_history(session, name)
            if c.id == claim.id
        ]
    snapshot, budget_s = _timed_snapshot(database, claim.spec, evaluator)
    if stored is not None and (stored.data_hash, stored.data_state) == (
        snapshot.data_hash,
        snapshot.state,
    ):
        verdict = board.stored_verdict(stored.body)
        return board.with_overlays(database, verdict, claim.spec, snapshot.state)
    outcome = _evaluate_look(claim.spec, snapshot, looks, evaluator, budget_s)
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
    return board.with_overlays(database, verdict, claim.spec, snapshot.state)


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
