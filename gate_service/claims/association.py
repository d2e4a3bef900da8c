"""`association`: is there any association between x and the outcome (a "pairwise law")?

Passes iff the two-sided (1 - alpha) interval of the correlation lies
wholly on the stated side of 0 (`nonzero`: excludes 0): the bootstrap's, or
for a cluster scheme the cluster t interval on Fisher's z scale (and on a
crossed design the wider of it and the crossed bootstrap's;
`resampling.reported_interval`).

On iid units (without `residualize`) a pass also needs the permutation test of
the correlation (x against y, every pairing equally likely under independence)
at the same level: one-sided p < alpha / 2 on the claimed side (`nonzero`: the
two-sided p < alpha). The percentile interval of a Spearman correlation at a
few tens of units undercovers at the small levels of a sequential look (the
Pocock looks of docs/sequential.md passed 0.053 of null datasets against
0.025); the permutation p holds its level at every n and level, exactly where
all n! pairings are listed (n <= 7) and by Monte Carlo with enough draws for
the level (`permutation_draws`) beyond. Only clusters or crossed levels are
exchangeable under the other schemes, and only where x is constant within
them, so there the scheme's interval decides alone (docs/sequential.md).

With `residualize: [key1, key2]` the outcome is first replaced by its
residual after the additive main effects of the two keys (a two-way
least-squares fit, `stats.two_way_residuals`, on the claim's units after
`where`). The fit is made once on all units and held fixed: the bootstrap
resamples only the correlation of x with the fixed residuals, as the paper
holds fitted models fixed; `tests["residualize"]` says so.
"""

from __future__ import annotations

import math

import numpy as np

from gate_service.stats import (
    bootstrap_correlation,
    permutation_correlation_test,
    two_way_residuals,
)
from gate_service.stats.design_simulation import simulate_standard_errors
from gate_service.stats.weights import ResamplingScheme
from schemas import ExperimentSpec
from schemas.claims import AssociationClaim
from schemas.verdicts import VerdictName

from .base import (
    ClaimData,
    ClaimRefused,
    Evaluation,
    Inconclusive,
    Report,
    interval,
    level_text,
    metric_value,
    p_text,
    pvalue,
    report_extras,
    signed,
)
from .checks import in_unit, label, measure, numeric_covariate
from .frame import FloatArray, build_frame
from .resampling import (
    MIN_CORRELATION_UNITS,
    bootstrap_interval,
    correlation_power,
    resampling,
)

#: An outcome whose most common value holds most units and at most this many units
#: differ from it is near-degenerate (its events are those units).
RARE_EVENTS = 10
#: Monte Carlo permutations of the conditional test where C(n, k) is too many to list.
PERMUTATIONS = 10_000

#: the unit table is enough (see `registry.ClaimKind`)
NEEDS_ROWS = False
_SIDE = {"positive": "above 0", "negative": "below 0", "nonzero": "excludes 0"}


def validate(spec: AssociationClaim, experiment: ExperimentSpec, unit: tuple[str, ...]) -> None:
    """Registration-time checks of the fields of an association claim."""
    measure("outcome", spec.outcome, experiment)
    if spec.x.covariate is not None:
        numeric_covariate("x.covariate", spec.x.covariate, experiment)
    if spec.x.measure is not None:
        measure("x.measure", spec.x.measure, experiment)
        if spec.x.measure == spec.outcome:
            raise ClaimRefused("x.measure: x and outcome are the same measure")
    if spec.residualize is not None:
        first, second = spec.residualize
        if first == second:
            raise ClaimRefused(f"residualize: the two keys are the same ({first!r})")
        for name in spec.residualize:
            if experiment.covariates.get(name) == "real":
                raise ClaimRefused(f"residualize: covariate {name!r} is real, not a factor")
            label("residualize", name, spec, experiment)
        in_unit("residualize", spec.residualize, unit, experiment)


def evaluate(spec: AssociationClaim, data: ClaimData, report: Report) -> Evaluation:
    frame = build_frame(spec, data)
    report.n_units, report.n_rows = frame.n, frame.total_rows
    x_name = spec.x.covariate if spec.x.covariate is not None else spec.x.measure
    assert x_name is not None
    y = frame.numeric(spec.outcome)
    x = frame.numeric(x_name)
    scheme = resampling(spec, frame, minimum=MIN_CORRELATION_UNITS, what="a correlation")
    scheme.record(report)
    report.power = correlation_power(frame.n, spec.alpha)
    y_name = spec.outcome
    if spec.residualize is not None:
        first, second = spec.residualize
        fit = two_way_residuals(y, frame.codes(first), frame.codes(second))
        y, y_name = fit.residuals, f"residual {spec.outcome}"
        report.tests["residualize"] = {
            "keys": [first, second],
            "model": f"{spec.outcome} ~ 1 + {first} + {second} (additive, least squares)",
            "n_parameters": fit.n_parameters,
            "r_squared": fit.r_squared,
            "held_fixed": True,
            "note": "fitted once on all units and held fixed under the bootstrap; only "
            "the correlation of x with the residual is resampled",
        }
    for name, values in ((y_name, y), (x_name, x)):
        if float(values.min()) == float(values.max()):
            raise Inconclusive(f"{name} is constant over the {frame.n} units: no correlation")
    rare = None if spec.residualize is not None else rare_outcome(y)
    if rare is not None and scheme.scheme.kind != "iid":
        raise Inconclusive(
            f"{rare} events: too few for a {scheme.scheme.kind} bootstrap of a correlation "
            f"with a binary or near-degenerate {spec.outcome} (at most {RARE_EVENTS} units "
            "off its most common value): resamples without an event leave it undefined, and "
            "no test conditional on the event count holds under the dependence"
        )
    result, reported = bootstrap_interval(
        spec,
        scheme,
        lambda resampled, bootstrap: bootstrap_correlation(
            x, y, resampled, kind=spec.metric, options=bootstrap
        ),
        what=f"the {spec.metric} correlation",
        support=(-1.0, 1.0),
        fisher_z=True,
    )
    report.metric = metric_value(spec.metric, result.estimate)
    report.estimate = result.estimate
    reported.record(report)
    if scheme.scheme.kind in SIMULATED_SCHEMES and report_extras():
        _simulate_design(spec, x, y, scheme.scheme, report)
    low, high = reported.ci
    holds = {
        "positive": low > 0.0,
        "negative": high < 0.0,
        "nonzero": low > 0.0 or high < 0.0,
    }[spec.direction]
    side = _SIDE[spec.direction]
    head = (
        f"{spec.metric}({x_name}, {y_name}) {signed(result.estimate)}, "
        f"{level_text(spec.alpha)} CI {interval(reported.ci)}"
    )
    also = ""
    if rare is not None or _binary(y):
        verdict, why = _permutation_decides(spec, x, y, holds, report)
        if verdict is not None:
            return report.build(verdict, f"{head}; {why}")
    elif holds and scheme.scheme.kind == "iid" and spec.residualize is None:
        independent, why = _independence_test(spec, x, y, report)
        if not independent:
            return report.build("fail", f"{head}; {why}")
        also = f", {why}"
    if holds:
        text = f"{head} lies {side}" if spec.direction != "nonzero" else f"{head} excludes 0"
        return report.build("pass", text + also)
    if spec.direction == "nonzero":
        return report.build("fail", f"{head} includes 0")
    return report.build("fail", f"{head} does not lie wholly {side}")


#: Schemes whose units needed are simulated (no formula holds for them; `design_simulation`).
SIMULATED_SCHEMES = frozenset({"cluster", "crossed", "shared"})


def _simulate_design(
    spec: AssociationClaim, x: FloatArray, y: FloatArray, scheme: ResamplingScheme, report: Report
) -> None:
    """The correlation's standard error at other sizes of the claim's own design, simulated
    from these units (``tests["design_simulation"]``): what `verdicts.units_needed` reads
    for the units needed at any stated effect. Seeded by the claim's seed, so the same
    spec and data give the same entry; a fixed cost (`design_simulation.FACTORS` x
    `DRAWS` weighted correlations on these units)."""
    simulated = simulate_standard_errors(
        x, y, scheme, metric=spec.metric, rng=np.random.default_rng([spec.seed, 7])
    )
    if len(simulated.levels) < 2:
        return
    report.tests["design_simulation"] = {
        **simulated.as_dict(),
        "note": f"sd of the {spec.metric} correlation over {simulated.draws} designs per size, "
        f"each drawing that many levels per key with replacement from these "
        f"{'/'.join(str(n) for n in simulated.pilot_levels)} (the {scheme.kind} scheme at "
        "another size): the units needed at a stated effect are read from it",
    }


def permutation_draws(level: float) -> int:
    """Monte Carlo permutations for a test at `level`: `PERMUTATIONS`, or 20 / level where
    that is more, so that the smallest attainable p (1 / (1 + draws)) is level / 20."""
    return max(PERMUTATIONS, math.ceil(20.0 / level))


def _independence_test(
    spec: AssociationClaim, x: FloatArray, y: FloatArray, report: Report
) -> tuple[bool, str]:
    """The permutation test of a pass on iid units (module docstring): whether its p on
    the claimed side is below the claim's level, and why in words; recorded in
    ``tests["permutation"]``."""
    one_sided = spec.direction != "nonzero"
    level = spec.alpha / 2.0 if one_sided else spec.alpha
    test = permutation_correlation_test(
        x,
        y,
        kind=spec.metric,
        rng=np.random.default_rng([spec.seed, 3]),
        n_resamples=permutation_draws(level),
        max_pairings=math.factorial(7),
    )
    p = {"positive": test.p_greater, "negative": test.p_less, "nonzero": test.p_two_sided}[
        spec.direction
    ]
    name = "exact permutation" if test.exact else "Monte Carlo permutation"
    holds = p < level
    report.tests["permutation"] = {
        "p": p,
        "p_decision": min(1.0, p * spec.alpha / level),
        "exact": test.exact,
        "n_permutations": test.n_permutations,
        "level": level,
        "note": "iid units: every pairing of x with the outcome is equally likely under "
        "independence; a pass needs the interval and this p below the level",
    }
    why = f"the {name} {p_text(p)} {'<' if holds else '>='} {level:g}"
    return holds, f"and {why}" if holds else f"but {why}"


def _binary(values: FloatArray) -> bool:
    return int(np.unique(values).size) == 2


def rare_outcome(y: FloatArray) -> int | None:
    """The count of units off y's most common value where that value holds more than half
    of the units and the rest are at most `RARE_EVENTS` (the events of a rare outcome);
    None otherwise."""
    _, counts = np.unique(y, return_counts=True)
    off = int(y.size - counts.max())
    return off if 2 * int(counts.max()) > y.size and off <= RARE_EVENTS else None


def _permutation_decides(
    spec: AssociationClaim, x: FloatArray, y: FloatArray, holds: bool, report: Report
) -> tuple[VerdictName | None, str]:
    """For a binary or near-degenerate outcome on iid units: the permutation test of the
    correlation conditional on the observed values (the event count) decides with the
    interval; too few events for any p below the level make the claim inconclusive.

    Returns (verdict, why): verdict None where the interval alone decides as usual.
    """
    one_sided = spec.direction != "nonzero"
    level = spec.alpha / 2.0 if one_sided else spec.alpha
    test = permutation_correlation_test(
        x,
        y,
        kind=spec.metric,
        rng=np.random.default_rng([spec.seed, 2]),
        n_resamples=PERMUTATIONS,
    )
    p = {"positive": test.p_greater, "negative": test.p_less, "nonzero": test.p_two_sided}[
        spec.direction
    ]
    smallest = test.min_attainable_p * (1.0 if one_sided else 2.0)
    report.tests["permutation"] = {
        "p": p,
        "p_decision": min(1.0, p * spec.alpha / level),
        "exact": test.exact,
        "events": test.events,
        "n_permutations": test.n_permutations,
        "min_attainable_p": smallest,
        "level": level,
        "note": "conditional on the observed outcome values (the event count): "
        "exact over every choice of the event units where they can be listed",
    }
    events = test.events if test.events is not None else rare_outcome(y)
    what = f"{events} event{'s' if events != 1 else ''}" if events is not None else "the outcome"
    if test.exact and smallest >= level:
        return "inconclusive", (
            f"{what}: too few: at n = {test.n} the smallest attainable exact permutation p "
            f"is {pvalue(smallest)} >= {level:g}"
        )
    name = "exact permutation" if test.exact else "Monte Carlo permutation"
    if holds and p < level:
        return "pass", f"and the {name} {p_text(p)} < {level:g} ({what})"
    if holds:
        return "fail", f"but the {name} {p_text(p)} >= {level:g} ({what})"
    return None, ""
