"""`contrast`: does condition A beat condition B, paired by unit?

Two forms:
- by levels: `factor` (a unit key or covariate), `levels: [A, B]` (compared
  as text: 6 matches "6"), `paired_by` keys (default: the claim's unit keys
  other than the factor). One difference d = y(A) - y(B) per pairing group;
  several units of one level in a group are averaged; groups lacking a level
  are dropped (counted in tests["pairs"]).
- by measures: `measures: [a, b]`, d = a - b within each unit.

Passes iff the reported interval of mean d (`resampling.reported_interval`:
the t interval for fewer than 60 iid pairs, the cluster t for a cluster
scheme, else the bootstrap's) lies on the stated side of 0 (`nonzero`:
excludes 0) and the two-sided sign-flip p < alpha, at every n: exact
enumeration up to n = 20, Monte Carlo (10,000 sign patterns) above. Above
n = 20 the bootstrap interval alone passed 0.073 (n = 21) and 0.079
(n = 25) of null contrasts, nominal 0.05; with the t interval and the
sign-flip condition 0.046 and 0.049 (`calibration.contrasts`).
The reason names the sign-flip test (exact or Monte Carlo) that decided.

``estimand: median`` decides on the exact sign test and the order-statistic interval
instead (`_median`), which hold under skew (independent pairs only).

Zero variance: differences whose sd is at most 1e-9 * max(|mean|, tiny)
(relative to their size, so that one ulp of rounding, e.g. ten differences
of 0.05 against ten of 0.05000000000000002, cannot decide) make the claim
inconclusive: neither the t-test nor an interval is defined.

Volume guard: a contrast over a diversity factor needs `volume_control`
(checked at registration); the compared arms must then have equal budget
in every pair, else the claim is refused as volume-confounded.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy import stats

from gate_service.stats import (
    bootstrap_mean,
    median_test,
    minimum_detectable_mean_difference,
    paired_t_test,
    sign_flip_test,
)
from schemas import ExperimentSpec
from schemas.claims import ContrastClaim
from schemas.verdicts import PowerReport

from .base import (
    ClaimData,
    ClaimRefused,
    Evaluation,
    Inconclusive,
    Report,
    finite,
    interval,
    level_text,
    metric_value,
    p_text,
    pvalue,
    signed,
)
from .checks import in_unit, label, measure
from .frame import FloatArray, Frame, build_frame, normalise
from .names import is_diversity_contrast
from .resampling import MIN_PAIRS, T_INTERVAL_BELOW, bootstrap_interval, resampling

#: the unit table is enough (see `registry.ClaimKind`)
NEEDS_ROWS = False
MAX_EXACT_N = 20
SIGN_FLIP_RESAMPLES = 10_000
_BUDGET_TOLERANCE = 1e-9
#: sd <= this * max(|mean|, tiny) counts as zero variance
ZERO_VARIANCE_TOLERANCE = 1e-9


def validate(spec: ContrastClaim, experiment: ExperimentSpec, unit: tuple[str, ...]) -> None:
    """Registration-time checks of a contrast's fields, its pairing and its volume control."""
    if spec.outcome is not None:
        measure("outcome", spec.outcome, experiment)
    if spec.measures is not None:
        a, b = spec.measures
        measure("measures", a, experiment)
        measure("measures", b, experiment)
        if a == b:
            raise ClaimRefused(f"measures: the two measures must differ, got [{a!r}, {b!r}]")
    else:
        factor = spec.factor
        assert factor is not None and spec.levels is not None
        label("factor", factor, spec, experiment)
        in_unit("factor", [factor], unit, experiment)
        if normalise(spec.levels[0]) == normalise(spec.levels[1]):
            raise ClaimRefused(f"levels: the two levels must differ, got {list(spec.levels)}")
        for name in spec.paired_by:
            if name == factor:
                raise ClaimRefused(f"paired_by: {name!r} is the factor itself")
            label("paired_by", name, spec, experiment)
        in_unit("paired_by", spec.paired_by, unit, experiment)
        if not spec.paired_by and factor not in unit:
            raise ClaimRefused(
                f"paired_by: a contrast over covariate {factor!r} needs paired_by keys"
            )
        pairing = spec.paired_by or tuple(k for k in unit if k != factor)
        if not pairing:
            raise ClaimRefused(
                f"paired_by: the unit {list(unit)} has no key besides the factor to pair by"
            )
        for name in spec.bootstrap.keys:
            if name in experiment.unit_keys and name not in pairing:
                raise ClaimRefused(
                    f"bootstrap.keys: {name!r} is not one of the pairing keys {list(pairing)}; "
                    "the contrast resamples pairs"
                )
    if is_diversity_contrast(spec):
        if spec.volume_control is None:
            raise ClaimRefused(
                f"volume_control: a contrast over the diversity factor {spec.factor!r} is "
                "volume-confounded unless it declares volume_control: {budget: <measure or "
                "covariate>} and the compared arms have equal budget"
            )
    if spec.volume_control is not None:
        budget = spec.volume_control.budget
        if budget not in experiment.measures and budget not in experiment.covariates:
            raise ClaimRefused(
                f"volume_control.budget: {budget!r} is not a measure or covariate of "
                f"{experiment.name!r}"
            )


def _same(values: list[float]) -> bool:
    low, high = min(values), max(values)
    return high - low <= _BUDGET_TOLERANCE * max(1.0, abs(high), abs(low))


def _by_levels(spec: ContrastClaim, frame: Frame) -> tuple[FloatArray, Frame, dict[str, Any]]:
    """Per-group differences, the frame of pairs, and the pairs' test entries."""
    factor, levels = spec.factor, spec.levels
    assert factor is not None and levels is not None and spec.outcome is not None
    wanted = (normalise(levels[0]), normalise(levels[1]))
    in_levels = np.array([k in wanted for k in frame.keys(factor)], dtype=bool)
    arms = frame.subset(in_levels)
    pairing = spec.paired_by or tuple(k for k in frame.unit if k != factor)
    level_of = arms.keys(factor)
    group_keys = list(zip(*(arms.keys(k) for k in pairing), strict=True)) if arms.n else []
    y = arms.numeric(spec.outcome)
    budget_name = spec.volume_control.budget if spec.volume_control is not None else None
    budget = arms.numeric(budget_name) if budget_name is not None and arms.n else None

    cells: dict[tuple[str, ...], dict[str, list[int]]] = {}
    for i, (group, level) in enumerate(zip(group_keys, level_of, strict=True)):
        cells.setdefault(group, {wanted[0]: [], wanted[1]: []})[level].append(i)
    complete = [g for g in sorted(cells) if all(cells[g][lv] for lv in wanted)]
    dropped = len(cells) - len(complete)

    differences, labels, rows, unequal = [], [], [], []
    for group in complete:
        first, second = cells[group][wanted[0]], cells[group][wanted[1]]
        differences.append(float(np.mean(y[first])) - float(np.mean(y[second])))
        members = [arms.labels[i] for i in first + second]
        labels.append(
            {
                k: v
                for k, v in members[0].items()
                if all(m.get(k, object()) == v for m in members[1:])
            }
        )
        rows.append(int(arms.n_rows[first + second].sum()))
        if budget is not None and not _same([float(budget[i]) for i in first + second]):
            unequal.append(
                f"{'/'.join(group)}: {sorted({float(budget[i]) for i in first})} vs "
                f"{sorted({float(budget[i]) for i in second})}"
            )
    tests: dict[str, Any] = {
        "pairs": {
            "factor": factor,
            "levels": list(wanted),
            "paired_by": list(pairing),
            "n_pairs": len(complete),
            "n_dropped": dropped,
        }
    }
    if budget_name is not None:
        if unequal:
            shown = "; ".join(unequal[:5]) + ("; ..." if len(unequal) > 5 else "")
            raise ClaimRefused(
                f"volume_control.budget: {budget_name!r} differs between {factor} = {wanted[0]} "
                f"and {factor} = {wanted[1]} in {len(unequal)} of {len(complete)} pairs "
                f"({shown}); the contrast is volume-confounded"
            )
        tests["volume_control"] = {"budget": budget_name, "equal": True, "n_pairs": len(complete)}
    pairs = Frame(
        unit=tuple(pairing),
        labels=tuple(labels),
        measures={"difference": np.array(differences, dtype=np.float64)},
        n_rows=np.array(rows, dtype=np.int64),
        experiment=frame.experiment,
    )
    return pairs.measures["difference"], pairs, tests


def _by_measures(spec: ContrastClaim, frame: Frame) -> tuple[FloatArray, Frame, dict[str, Any]]:
    assert spec.measures is not None
    a, b = spec.measures
    tests: dict[str, Any] = {}
    if spec.volume_control is not None:
        tests["volume_control"] = {
            "budget": spec.volume_control.budget,
            "equal": True,
            "n_pairs": frame.n,
            "note": "both measures are taken on the same unit",
        }
    return frame.numeric(a) - frame.numeric(b), frame, tests


def paired_differences(spec: ContrastClaim, data: ClaimData) -> tuple[FloatArray, list[str]]:
    """The paired differences d (n,) in the pairs' table order, and each pair's name
    (an anytime-valid claim's sequence, `gate_service.verdicts.sequential`)."""
    frame = build_frame(spec, data)
    d, pairs, _ = (
        _by_measures(spec, frame) if spec.measures is not None else _by_levels(spec, frame)
    )
    return d, [pairs.unit_name(labels) for labels in pairs.labels]


def evaluate(spec: ContrastClaim, data: ClaimData, report: Report) -> Evaluation:
    frame = build_frame(spec, data)
    if spec.measures is not None:
        d, pairs, tests = _by_measures(spec, frame)
        label = "mean paired difference"
    else:
        d, pairs, tests = _by_levels(spec, frame)
        label = "mean paired difference"
    report.tests.update(tests)
    report.n_units, report.n_rows = pairs.n, pairs.total_rows
    scheme = resampling(spec, pairs, minimum=MIN_PAIRS, what="a paired contrast")
    scheme.record(report)
    n = pairs.n
    if spec.estimand == "median":
        return _median(spec, d, scheme.scheme.kind, report)
    mean = float(np.mean(d))
    sd = float(np.std(d, ddof=1))
    report.metric = metric_value("mean_difference", mean)
    report.estimate = mean
    report.power = PowerReport(
        mde=finite(minimum_detectable_mean_difference(n, sd, alpha=spec.alpha, method="t").effect),
        note=f"minimum detectable mean difference at n = {n} pairs (80% power, two-sided "
        f"alpha = {spec.alpha:g}, t quantiles)",
    )
    if not np.any(d != 0.0):
        raise Inconclusive(f"all {n} paired differences are 0: nothing to contrast")
    if not math.isfinite(sd) or sd <= ZERO_VARIANCE_TOLERANCE * max(
        abs(mean), np.finfo(np.float64).tiny
    ):
        raise Inconclusive(
            f"the {n} paired differences have zero variance (all {signed(mean)}): "
            "the t-test and the interval are undefined"
        )
    t = paired_t_test(d)
    flip = sign_flip_test(
        d,
        rng=np.random.default_rng([spec.seed, 1]),
        n_resamples=SIGN_FLIP_RESAMPLES,
        max_exact_n=MAX_EXACT_N,
    )
    report.tests["t"] = {"statistic": t.statistic, "df": t.df, "p": t.p}
    report.tests["sign_flip"] = {
        "p": flip.p,
        "exact": flip.exact,
        "min_attainable_p": flip.min_attainable_p,
    }
    _, reported = bootstrap_interval(
        spec,
        scheme,
        lambda resampled, bootstrap: bootstrap_mean(d, resampled, options=bootstrap),
        what="the mean difference",
        mean_of=d,
    )
    reported.record(report)
    low, high = reported.ci
    head = f"{label} {signed(mean)}, {level_text(spec.alpha)} CI {interval(reported.ci)}"
    side_ok = on_claimed_side(spec.direction, low, high)
    # at a small n no sign pattern can reach alpha: say so whatever else failed
    hopeless = (
        f"; no contrast of {n} pairs can pass: the smallest attainable exact sign-flip p is "
        f"{pvalue(flip.min_attainable_p)} >= {spec.alpha:g}"
        if flip.exact and flip.min_attainable_p >= spec.alpha
        else ""
    )
    if not side_ok:
        if low > 0.0 or high < 0.0:
            wrong = "above" if low > 0.0 else "below"
            stated = "above" if spec.direction == "greater" else "below"
            return report.build("fail", f"{head} lies {wrong} 0, not {stated} as claimed{hopeless}")
        return report.build("fail", f"{head} includes 0{hopeless}")
    test = "exact sign-flip" if flip.exact else "Monte Carlo sign-flip"
    if flip.p >= spec.alpha:
        attainable = (
            f"the smallest attainable at n = {n} is {pvalue(flip.min_attainable_p)}"
            if flip.exact
            else f"{flip.n_patterns:,} sign patterns"
        )
        return report.build(
            "fail",
            f"{head} excludes 0, but the {test} {p_text(flip.p)} >= {spec.alpha:g} ({attainable})",
        )
    if scheme.scheme.kind == "iid" and SKEW_GUARD_FROM <= n < T_INTERVAL_BELOW:
        # only a pass is in question: the interval and mde stay on the verdict
        skew_guard(d, spec.direction, report)
    return report.build(
        "pass", f"{head} excludes 0 and the {test} {p_text(flip.p)} < {spec.alpha:g}"
    )


def on_claimed_side(direction: str, low: float, high: float) -> bool:
    """Whether the interval [low, high] lies on the side of 0 the contrast claims."""
    return {"greater": low > 0.0, "less": high < 0.0, "nonzero": low > 0.0 or high < 0.0}[
        direction
    ]


def _median(spec: ContrastClaim, d: FloatArray, scheme: str, report: Report) -> Evaluation:
    """``estimand: median``: the exact sign test and the order-statistic interval
    (`stats.median_test`), which assume no symmetry, so skewed differences keep the level.

    Passes iff the interval lies on the stated side of 0 and the two-sided sign-test
    p < alpha. Independent pairs only: the signs are exchangeable coin flips only when
    the pairs are independent, so another scheme is inconclusive.
    """
    n = int(d.size)
    result = median_test(d, alpha=spec.alpha)
    report.metric = metric_value("median_difference", result.median)
    report.estimate = result.median
    report.tests["differences_sd"] = finite(float(np.std(d, ddof=1))) if n >= 2 else None
    report.tests["sign_test"] = {
        "p": result.p,
        "positive": result.positive,
        "nonzero": result.nonzero,
        "smallest_p": result.smallest_p,
        "order_statistic": result.k,
        "coverage": result.coverage,
    }
    if scheme != "iid":
        raise Inconclusive(
            f"estimand median: the sign test is exact for independent pairs only, and this "
            f"design's scheme is {scheme}; state estimand: mean, or pairs that are independent"
        )
    if not np.any(d != 0.0):
        raise Inconclusive(f"all {n} paired differences are 0: nothing to contrast")
    if result.ci is None:
        return report.build(
            "fail",
            f"median paired difference {signed(result.median)}: no median contrast of {n} "
            f"pairs can pass at alpha = {spec.alpha:g} (the interval needs more pairs; the "
            f"smallest attainable sign-test p is {pvalue(result.smallest_p)})",
        )
    assert result.k is not None and result.coverage is not None  # they come with the ci
    report.ci = result.ci
    low, high = result.ci
    head = (
        f"median paired difference {signed(result.median)}, order-statistic "
        f"{result.coverage:.1%} CI {interval(result.ci)} (d_({result.k}) to "
        f"d_({n - result.k + 1}) of {n})"
    )
    side_ok = on_claimed_side(spec.direction, low, high)
    test = f"the exact sign test ({result.positive} of {result.nonzero} nonzero positive)"
    if not side_ok:
        where = "includes 0" if low <= 0.0 <= high else "lies on the other side of 0"
        return report.build("fail", f"{head} {where}")
    if result.p >= spec.alpha:
        return report.build("fail", f"{head} excludes 0, but {test} {p_text(result.p)}")
    return report.build("pass", f"{head} excludes 0 and {test} {p_text(result.p)}")


#: The skewness guard's range: from 10 pairs (below, a sample skewness says nothing
#: calibrated, and the sign-flip test's smallest p already bounds n <= 5) to the t
#: interval's `T_INTERVAL_BELOW`.
SKEW_GUARD_FROM = 10


def skew_limit(n: int) -> float:
    """The largest |sample skewness| of n iid differences a mean contrast accepts below
    `T_INTERVAL_BELOW` pairs: 0.3 ((n - 7) / 3)^0.6 from n = 10 (0.30 at 10, 0.72 at
    20, 1.26 at 40). Fitted so that lognormal(0, 1) nulls, one-sided on their
    skewed side, pass at most about 0.025 with the t interval (40,000 simulated datasets
    per n: 0.023 at n = 10, 0.019 at 20; `calibration.skew` checks it)."""
    return 0.3 * ((max(n, 10) - 7) / 3.0) ** 0.6


def skew_guard(d: FloatArray, direction: str, report: Report) -> None:
    """Refuse a mean of few iid differences skewed against the side it would pass on.

    A sample that misses a long right tail has a low mean and a low sd, so right skew
    (g1 > 0) inflates passes below 0 (``less``, or ``nonzero`` with a negative mean),
    and left skew passes above 0; skew toward the claimed side makes the t test
    conservative (0.001 of lognormal nulls passed ``greater`` at n = 10), so it is let
    through.

    Raises:
        Inconclusive: the sample skewness (adjusted Fisher-Pearson, scipy.stats.skew with
            bias=False) lies beyond `skew_limit(n)` against the side of the claim.
    """
    n = int(d.size)
    skewness = float(stats.skew(d, bias=False)) if n >= 3 else 0.0
    limit = skew_limit(n)
    side = {"greater": 1.0, "less": -1.0}.get(direction, 1.0 if float(np.mean(d)) >= 0 else -1.0)
    report.tests["skewness"] = {"g1": finite(skewness), "limit": limit, "n": n}
    if math.isfinite(skewness) and side * skewness < -limit:
        raise Inconclusive(
            f"the {n} paired differences are skewed against the claimed side (sample "
            f"skewness {skewness:+.2f}, beyond {limit:.2f} at n = {n}): the t interval and "
            "the sign-flip test of a mean assume symmetry (they passed 0.149 of skewed "
            "nulls at n = 10, nominal 0.025); add pairs"
        )
