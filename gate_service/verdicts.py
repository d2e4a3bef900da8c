"""Registering, evaluating and reporting claims: the service side of the gate.

Evaluation reads a snapshot (unit table, raw rows where needed, entities), computes
the verdict outside any write transaction (it may take seconds and must not hold the
SQLite write lock), then stores claim and verdict in one short transaction. A verdict
is a function of (spec, data): evaluating again on unchanged data returns the stored
verdict byte for byte.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import TypeAdapter

from schemas import ClaimSpec, ExperimentSpec, Verdict
from schemas.verdicts import FamilyAdjustment

from . import __version__
from .db import claims as claim_store
from .db import entities, experiments, results
from .db.engine import Database, begin_write
from .db.models import ClaimRow
from .db.store_util import iso, utcnow
from .errors import Conflict, Invalid, NotFound
from .families import adjust
from .hashing import content_hash

CLAIM: TypeAdapter[ClaimSpec] = TypeAdapter(ClaimSpec)


def claim_hash(spec: Any) -> str:
    """The identity of a claim's content; ``preregister`` is an action, not content."""
    body = spec.model_dump(mode="json", exclude={"preregister"})
    return content_hash(body)


@dataclass(frozen=True)
class Registration:
    claim: str
    claim_version: int
    preregistered: bool
    status: str = "registered"


def _refused(exc: Exception) -> Invalid:
    return Invalid(str(exc))


def _snapshot(database: Database, spec: Any) -> tuple[Any, str, str, ExperimentSpec]:
    from .claims import ClaimData, RawRow, needs_rows

    with database.session() as session:
        _, experiment = experiments.require(session, spec.experiment)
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
    return data, table.data_hash, state, experiment


def _verdict(spec: Any, claim: ClaimRow, data: Any, data_hash: str) -> Verdict:
    from .claims import ClaimRefused, evaluate_claim

    try:
        evaluation = evaluate_claim(spec, data)
    except ClaimRefused as exc:
        raise _refused(exc) from exc
    return Verdict(
        claim=spec.name,
        claim_version=claim.version,
        kind=spec.kind,
        **dict(evaluation),
        expect=spec.expect,
        spec_hash=claim.spec_hash,
        data_hash=data_hash,
        gate_version=__version__,
        evaluated_at=iso(utcnow()),
        preregistered=claim.preregistered,
        stale=False,
    )


def submit(database: Database, spec: Any) -> Verdict | Registration:
    """``POST /claims``: register a new version if the spec changed, then evaluate
    (unless ``preregister``). Nothing is stored when the claim is refused."""
    from .claims import ClaimRefused, validate_against_experiment

    digest = claim_hash(spec)
    with database.session() as session:
        _, experiment = experiments.require(session, spec.experiment)
        n_rows = experiments.get(session, spec.experiment).n_rows
        current = claim_store.latest(session, spec.name)
    try:
        validate_against_experiment(spec, experiment)
    except ClaimRefused as exc:
        raise _refused(exc) from exc
    if current is not None and current.spec_hash == digest:
        # the same claim again: a preregistered one waits for data, anything else is judged
        if spec.preregister and not n_rows:
            return Registration(current.name, current.version, current.preregistered, "unchanged")
        return evaluate(database, spec.name)
    if spec.preregister and n_rows:
        raise Invalid(
            f"preregister: experiment {spec.experiment!r} already holds {n_rows} rows; a claim "
            "can only be preregistered before any of its data exist"
        )

    def store(session: Any, preregistered: bool) -> ClaimRow:
        return claim_store.store(
            session,
            name=spec.name,
            kind=spec.kind,
            experiment=spec.experiment,
            spec_json=spec.model_dump_json(),
            spec_hash=digest,
            preregistered=preregistered,
            now=utcnow(),
        )

    if spec.preregister:
        with database.session() as session:
            row = store(session, True)
            session.commit()
            return Registration(row.name, row.version, True)
    data, data_hash, state, _ = _snapshot(database, spec)
    provisional = ClaimRow(
        name=spec.name,
        version=(current.version + 1) if current else 1,
        spec_hash=digest,
        preregistered=False,
    )
    verdict = _verdict(spec, provisional, data, data_hash)
    with database.session() as session:
        row = store(session, False)
        if row.version != provisional.version:  # another writer registered a version meanwhile
            session.rollback()
            raise Conflict(f"claim {spec.name!r} changed while it was evaluated; post it again")
        claim_store.add_verdict(session, row, verdict.model_dump_json(), data_hash, state, utcnow())
        session.commit()
    return with_overlays(database, verdict)


def evaluate(database: Database, name: str) -> Verdict:
    """``POST /claims/{name}/evaluate``: the latest version on the current data."""
    with database.session() as session:
        claim = claim_store.latest(session, name)
        if claim is None:
            raise NotFound(f"claim {name!r} is not registered")
        stored = claim_store.latest_verdict(session, claim.id)
    spec = CLAIM.validate_json(claim.spec)
    data, data_hash, state, _ = _snapshot(database, spec)
    if stored is not None and (stored.data_hash, stored.data_state) == (data_hash, state):
        return with_overlays(database, Verdict.model_validate_json(stored.body))
    verdict = _verdict(spec, claim, data, data_hash)
    with database.session() as session:
        begin_write(session)
        claim_store.add_verdict(
            session, claim, verdict.model_dump_json(), data_hash, state, utcnow()
        )
        session.commit()
    return with_overlays(database, verdict)


def _primary_p(verdict: Verdict) -> float | None:
    if verdict.p_boot is not None:
        return verdict.p_boot
    for test in ("overdispersion", "anova"):
        entry = verdict.tests.get(test)
        if isinstance(entry, dict) and isinstance(entry.get("p"), int | float):
            return float(entry["p"])
    return None


@dataclass(frozen=True)
class _Latest:
    claim: ClaimRow
    spec: Any
    verdict: Verdict | None
    stale: bool


def _latest_all(database: Database) -> list[_Latest]:
    out = []
    with database.session() as session:
        states: dict[str, str] = {}
        for claim in claim_store.latest_versions(session):
            spec = CLAIM.validate_json(claim.spec)
            stored = claim_store.latest_verdict(session, claim.id)
            if stored is None:
                out.append(_Latest(claim, spec, None, False))
                continue
            if claim.experiment not in states:
                _, experiment = experiments.require(session, claim.experiment)
                kinds = set(experiment.entities.values())
                states[claim.experiment] = claim_store.data_state(session, claim.experiment, kinds)
            verdict = Verdict.model_validate_json(stored.body)
            out.append(_Latest(claim, spec, verdict, stored.data_state != states[claim.experiment]))
    return out


def _family(latest: list[_Latest], spec: Any, verdict: Verdict) -> FamilyAdjustment | None:
    if spec.family is None:
        return None
    method: Literal["holm", "bh"] = spec.family_correction or "holm"
    members = [m for m in latest if m.verdict is not None and m.spec.family == spec.family]
    if not any(m.claim.name == spec.name for m in members):
        members.append(_Latest(ClaimRow(name=spec.name), spec, verdict, False))
    members.sort(key=lambda m: m.claim.name)
    with_p = [m for m in members if m.verdict is not None and _primary_p(m.verdict) is not None]
    raw = [_primary_p(m.verdict) for m in with_p if m.verdict is not None]
    adjusted = dict(
        zip(
            [m.claim.name for m in with_p],
            adjust([p for p in raw if p is not None], method),
            strict=True,
        )
    )
    mine = _primary_p(verdict)
    p_adjusted = adjusted.get(spec.name)
    outcome = verdict.verdict
    if outcome == "pass" and (p_adjusted is None or p_adjusted >= spec.alpha):
        outcome = "fail"
    return FamilyAdjustment(
        name=spec.family,
        correction=method,
        members=tuple(m.claim.name for m in members),
        p_raw=mine,
        p_adjusted=p_adjusted,
        verdict=outcome,
    )


def with_overlays(database: Database, verdict: Verdict) -> Verdict:
    """The stored verdict plus what depends on the moment: staleness and family adjustment."""
    latest = _latest_all(database)
    spec = next((m.spec for m in latest if m.claim.name == verdict.claim), None)
    stale = next((m.stale for m in latest if m.claim.name == verdict.claim), False)
    family = _family(latest, spec, verdict) if spec is not None else None
    return verdict.model_copy(update={"stale": stale, "family": family})


def dashboard(database: Database) -> dict[str, Any]:
    """``GET /verdicts``: the latest verdict of every claim, with a summary."""
    latest = _latest_all(database)
    verdicts = []
    for member in latest:
        if member.verdict is None:
            continue
        family = _family(latest, member.spec, member.verdict)
        verdicts.append(member.verdict.model_copy(update={"stale": member.stale, "family": family}))
    summary = {key: 0 for key in ("pass", "fail", "inconclusive", "descriptive")}
    for verdict in verdicts:
        summary[verdict.verdict] += 1
    return {
        "verdicts": [json.loads(v.model_dump_json()) for v in verdicts],
        "summary": {
            **summary,
            "stale": sum(v.stale for v in verdicts),
            "unevaluated": [m.claim.name for m in latest if m.verdict is None],
        },
    }


def list_claims(database: Database) -> list[dict[str, Any]]:
    with database.session() as session:
        return [_claim_info(c) for c in claim_store.latest_versions(session)]


def get_claim(database: Database, name: str) -> dict[str, Any]:
    with database.session() as session:
        claim = claim_store.latest(session, name)
        if claim is None:
            raise NotFound(f"claim {name!r} is not registered")
        return _claim_info(claim)


def _claim_info(claim: ClaimRow) -> dict[str, Any]:
    return {
        "name": claim.name,
        "version": claim.version,
        "kind": claim.kind,
        "experiment": claim.experiment,
        "spec": json.loads(claim.spec),
        "spec_hash": claim.spec_hash,
        "preregistered": claim.preregistered,
        "created_at": iso(claim.created_at),
    }
