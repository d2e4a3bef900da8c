"""A verdict's bootstrap distribution, recomputed: the stored verdict keeps no draws.

The evaluation is deterministic (same spec and data, same draws), so the draws
behind a verdict are recovered by evaluating its spec again on the current data
while `recording_bootstraps` notes every bootstrap the evaluator runs; the first
whose estimate is the verdict's (and whose interval is, where the verdict reports
the bootstrap's own percentile or BCa interval) is its distribution. That is only
possible while the data are those the verdict used: a stale verdict, or one whose
data hash differs from the current table's, gets a reason instead of draws.

The evaluation runs as a claim's does (`verdicts.service.replay_bootstraps`): in the
API's evaluation pool, under its time limit. One stopped at the limit raises
`DrawsStopped` (503: try again), which is not an answer about the verdict and so is
never cached as one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from schemas import ClaimSpec, Verdict

from ..db.engine import Database
from ..errors import GateError, Invalid
from ..verdicts import service
from ..verdicts.pool import TimedOut


class DrawsStopped(GateError):
    """The re-evaluation ran past the pool's time limit: no draws now, try again."""

    status_code = 503


@dataclass(frozen=True, eq=False)
class Draws:
    """The bootstrap behind a verdict.

    Attributes:
        what: the evaluator's name of the statistic, e.g. "the mean difference".
        distribution: (B,) the statistic per draw, NaN for degenerate draws.
    """

    what: str
    distribution: np.ndarray


def _close(a: float | None, b: float | None) -> bool:
    if a is None or b is None:
        return a is b
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)


def recompute(
    database: Database,
    spec: ClaimSpec,
    verdict: Verdict,
    evaluator: service.Evaluator = service.IN_PROCESS,
) -> Draws | str:
    """The draws of `verdict` (of the claim version `spec`), or why there are none; the
    evaluation runs in `evaluator` (raises `DrawsStopped` when it stops it at its limit)."""
    if verdict.ci is None:
        return "this verdict has no bootstrap interval"
    if verdict.stale:
        return (
            "the data changed since this verdict: re-evaluate the claim to see the "
            "distribution of the current data"
        )
    try:
        # the same read the service evaluates on (units, rows where needed, entities)
        snapshot = service.read_snapshot(database, spec)
    except GateError as exc:
        return f"the claim's data cannot be read: {exc.detail}"
    if snapshot.data_hash != verdict.data_hash:
        return "the unit table differs from the one this verdict used"
    look = verdict.sequential
    if look is not None and 0.0 < look.look_alpha < spec.alpha:
        # the look was decided at its own level (verdicts.sequential): its interval too
        spec = spec.model_copy(update={"alpha": look.look_alpha})
    try:
        recorded = service.replay_bootstraps(spec, snapshot.data, evaluator)
    except Invalid as exc:  # refused by the evaluator, or by its cost over the time limit
        return f"the claim cannot be evaluated on the current data: {exc.detail}"
    if isinstance(recorded, TimedOut):
        raise DrawsStopped(
            f"recomputing the bootstrap was stopped at the time limit of {recorded.limit_s:g} s "
            "(GATE_CLAIM_TIME_LIMIT_S); reload the page when the gate is less busy"
        )
    # the verdict's bootstrap: the one of its estimate (and, for a percentile or BCa
    # interval, of its interval); a cluster t or t interval is not a percentile of the
    # draws, and a crossed check bootstraps the same estimate after the claim's own scheme
    same = [(w, r) for w, r in recorded if _close(r.estimate, verdict.estimate)]
    exact = [
        (w, r) for w, r in same if _close(r.ci[0], verdict.ci[0]) and _close(r.ci[1], verdict.ci[1])
    ]
    for what, result in exact or same:
        return Draws(what, np.asarray(result.distribution))
    return (
        "evaluating the claim again did not reproduce this verdict's interval "
        f"(computed by gate {verdict.gate_version})"
    )
