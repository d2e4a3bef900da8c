"""From a claim's bootstrap spec to a resampling scheme over a frame, with minimum counts.

Minimum counts (below them the claim is inconclusive, and the reason says
how many are needed):
- units: `MIN_CORRELATION_UNITS` (5) for a correlation, `MIN_PAIRS` (3) for a
  contrast, `MIN_CURVES` (5) for a flatness claim;
- clusters: `MIN_CLUSTERS` (5) levels of every key of a cluster or crossed
  scheme;
- strata: every stratum of a stratified scheme needs `MIN_STRATUM` (2) units
  (a single-unit stratum would always be drawn once and add no variability).

`n_clusters` reports the levels of the cluster key (cluster), the strata
(stratified), for crossed the smaller of the two keys' level counts (the
binding one for the interval's width), and for shared the levels of the
union of its two keys (`MIN_CLUSTERS` of them at least); None for iid.

The reported interval (`reported_interval`, or `bootstrap_interval`, which
runs the bootstrap and calls it; every kind uses one of them), chosen by the
calibration in `calibration.clusters` and `.contrasts` (rates
of 1000 datasets unless said, nominal 0.05 two-sided, 0.025 one-sided):
- iid, the statistic a plain mean of per-unit values (`mean_of`), n below
  `T_INTERVAL_BELOW` (60): the t interval, mean +- t_(n-1) sd/sqrt(n)
  (``interval: t``). The percentile interval of a mean misses 0.19 at
  n = 5, 0.09 at n = 10 and 0.062 at n = 30 and 50 (0.067 at 50 on 4000
  datasets) where t misses 0.04-0.06; from n = 70 they agree (0.052 and 0.050).
- cluster (G levels): estimate +- t_(G-1) SE_boot sqrt(G/(G-1)), for any
  statistic (``interval: cluster_t``); sqrt(G/(G-1)) undoes the bootstrap's
  (G-1)/G variance. A null contrast of 7 clusters passes 0.145 of datasets
  under the percentile cluster interval, 0.054 under the cluster t (0.042
  at G = 5, the minimum).
  A correlation (`fisher_z`) takes the same t interval on Fisher's z scale,
  atanh(r) +- t_(G-1) SE sqrt(G/(G-1)) / (1 - r^2) (the delta method), mapped
  back with tanh: on the raw scale a large |r| comes with a small standard
  error, so the t statistic's tails are heavier than t's, and the interval
  undercovered at the small levels of sequential looks (a null of 10
  clusters of 4 at two-sided 0.0076 passed 53/10000 = 0.0053 against a
  one-sided 0.0038; docs/sequential.md).
- a one-way cluster scheme on a crossed design (another unit key with at
  least `MIN_CLUSTERS` levels that each recur in two or more clusters, such
  as source when pairs are clustered by target): no one-way interval holds
  the level (one-sided false passes 0.117 percentile and 0.107 cluster t on
  29 x 28 null pairs, 300 datasets), so the reported interval is the wider
  of the cluster t and the crossed bootstrap's (``interval:
  cluster_t_and_crossed``: 0.047 [0.026, 0.077]; 0.025 on 1000), and
  `Resampling.warnings` says so and names the crossed scheme to declare.
- otherwise the bootstrap's own interval (the spec's percentile or bca).
The verdict's p_boot is the two-sided p of the same method.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy import stats

from gate_service.stats import (
    BootstrapOptions,
    BootstrapResult,
    ResamplingScheme,
    TInterval,
    make_scheme,
    mean_t_interval,
    minimum_detectable_correlation,
    t_interval,
    weighted_pearson,
    weighted_spearman,
)
from schemas.claims import ClaimBase
from schemas.verdicts import BootstrapReport, IntervalName, PowerReport

from .base import ClaimRefused, Inconclusive, Report, finite
from .design import Design, design_scheme, weaker
from .frame import FloatArray, Frame, IntArray

MIN_CORRELATION_UNITS = 5
MIN_PAIRS = 3
MIN_CURVES = 5
MIN_CLUSTERS = 5
MIN_STRATUM = 2
#: More degenerate (undefined) draws than this fraction make the interval meaningless.
MAX_DEGENERATE_FRACTION = 0.5
#: Below this many units an iid mean reports the t interval (module docstring).
T_INTERVAL_BELOW = 60


@dataclass(frozen=True, eq=False)
class Resampling:
    """The claim's scheme over its units.

    Attributes:
        scheme: the resampling scheme of `spec.bootstrap`.
        n_clusters: see the module docstring.
        report: the verdict's bootstrap report (its `interval` is the spec's
            until `reported_interval` says which interval was reported).
        crossed: for a one-way cluster scheme on a crossed design, the crossed
            scheme over (cluster key, crossing key), whose interval the
            reported one must contain; None otherwise.
        crossed_keys: the keys of `crossed`.
        warnings: for the verdict's `warnings`.
    """

    scheme: ResamplingScheme
    n_clusters: int | None
    report: BootstrapReport
    crossed: ResamplingScheme | None = None
    crossed_keys: tuple[str, str] | None = None
    warnings: tuple[str, ...] = field(default=())

    def record(self, report: Report) -> None:
        """Put n_clusters, the bootstrap report and the warnings on the verdict's report."""
        report.n_clusters, report.bootstrap = self.n_clusters, self.report
        report.warnings = tuple(dict.fromkeys((*report.warnings, *self.warnings)))


def bootstrap_report(
    spec: ClaimBase,
    *,
    iid: bool = False,
    kind: str | None = None,
    keys: Sequence[str] = (),
    design: Design | None = None,
) -> BootstrapReport:
    """The verdict's bootstrap report: the scheme used, who chose it, and the design's."""
    stated = spec.bootstrap.scheme
    if iid:
        kind, keys = "iid", ()
    elif kind is None:
        kind, keys = stated or "iid", tuple(spec.bootstrap.keys)
    return BootstrapReport(
        scheme=kind,  # type: ignore[arg-type]
        keys=tuple(keys),
        n_boot=spec.n_boot,
        seed=spec.seed,
        interval=spec.bootstrap.interval,
        chosen_by=None if iid else ("design" if stated is None else "spec"),
        design=None if design is None else design.text(),
    )


def require_units(n: int, minimum: int, what: str) -> None:
    if n < minimum:
        raise Inconclusive(
            f"{n} independent unit{'s' if n != 1 else ''}: {what} needs at least {minimum}"
        )


def chosen_scheme(spec: ClaimBase, frame: Frame) -> tuple[str, tuple[str, ...], Design]:
    """The scheme to run: the spec's, or the design's where it names none (`design` module).

    Raises:
        ClaimRefused: a stated scheme weaker than the design's without a scheme_exception.
        Inconclusive: a key of the design's scheme has fewer than `MIN_CLUSTERS` levels
            (no interval over so few levels holds its level, whichever scheme is stated).
    """
    design = design_scheme(frame)
    stated = spec.bootstrap.scheme
    if stated is None:
        kind, names = design.kind, design.keys
    else:
        kind, names = stated, tuple(spec.bootstrap.keys)
        if weaker(kind, names, design) and not (spec.scheme_exception or "").strip():
            stated_text = f"{kind} over {list(names)}" if names else kind
            raise ClaimRefused(
                f"bootstrap.scheme: {stated_text} is weaker than the scheme the units imply, "
                f"{design.text()}; omit bootstrap.scheme to use it, or state why in "
                "scheme_exception"
            )
    counts: list[tuple[str, int]] = []
    if design.kind == "shared":
        counts = [
            (
                f"shared by {design.keys[0]!r} and {design.keys[1]!r}",
                shared_codes(frame, design.keys)[2],
            )
        ]
    elif design.kind in ("cluster", "crossed"):
        counts = [(f"of {name!r}", int(frame.codes(name).max()) + 1) for name in design.keys]
    for what, count in counts:
        if count < MIN_CLUSTERS:
            raise Inconclusive(
                f"{count} level{'s' if count != 1 else ''} {what}: the design is "
                f"{design.text()}, and no interval over fewer than {MIN_CLUSTERS} levels "
                "of a key holds its level"
            )
    return kind, names, design


def resampling(
    spec: ClaimBase,
    frame: Frame,
    *,
    minimum: int,
    what: str,
    keys: Sequence[str] | None = None,
    iid: bool = False,
) -> Resampling:
    """The claim's scheme over the frame's units, after the minimum counts.

    The scheme is `spec.bootstrap`'s, or, where it names none, the one the
    units imply (`chosen_scheme`); the report records which and why.

    Args:
        keys: override the scheme's keys (default `spec.bootstrap.keys`).
        iid: force an iid scheme (flatness resamples curves).

    Raises:
        Inconclusive: too few units, clusters or stratum members.
        ClaimRefused: a stated scheme weaker than the design's (`chosen_scheme`).
    """
    n = frame.n
    require_units(n, minimum, what)
    if iid:
        return Resampling(make_scheme("iid", n=n), None, bootstrap_report(spec, iid=True))
    kind, names, design = chosen_scheme(spec, frame)
    if keys is not None:
        names = tuple(keys)
    report = bootstrap_report(spec, kind=kind, keys=names, design=design)
    warnings: tuple[str, ...] = ()
    if spec.bootstrap.scheme is not None and weaker(kind, names, design):
        warnings = (
            f"bootstrap: the stated {kind} scheme is weaker than the design's, "
            f"{design.text()}; used because of the scheme_exception",
        )
    out = _scheme(frame, kind, names, report)
    if warnings:
        out = replace(out, warnings=(*out.warnings, *warnings))
    return out


def _scheme(frame: Frame, kind: str, names: tuple[str, ...], report: BootstrapReport) -> Resampling:
    n = frame.n
    if kind == "iid":
        return Resampling(make_scheme("iid", n=n), None, report)
    if kind == "shared":
        return _shared(frame, names, report)
    codes: list[IntArray] = [frame.codes(name) for name in names]
    levels = [int(c.max()) + 1 for c in codes]
    if kind in ("cluster", "crossed"):
        for name, count in zip(names, levels, strict=True):
            if count < MIN_CLUSTERS:
                raise Inconclusive(
                    f"{count} level{'s' if count != 1 else ''} of {name!r}: a {kind} bootstrap "
                    f"needs at least {MIN_CLUSTERS} clusters per key"
                )
        n_clusters = levels[0] if kind == "cluster" else min(levels)
        if kind == "cluster":
            crossing = crossing_key(frame, names[0], codes[0])
            if crossing is not None:
                key, other, count = names[0], crossing[0], crossing[1]
                return Resampling(
                    make_scheme(kind, codes),
                    n_clusters,
                    report,
                    crossed=make_scheme("crossed", [codes[0], frame.codes(other)]),
                    crossed_keys=(key, other),
                    warnings=(
                        f"bootstrap: a one-way cluster bootstrap by {key!r} on a crossed "
                        f"design ({count} levels of {other!r} each recur in several levels of "
                        f"{key!r}) ignores the correlation of units that share a {other!r} "
                        "and under-covers; the interval reported is the wider of the cluster "
                        f"t interval and the crossed bootstrap's; declare scheme: crossed, "
                        f"keys: [{key}, {other}]",
                    ),
                )
    else:
        sizes = np.bincount(codes[0])
        small = int(np.count_nonzero(sizes < MIN_STRATUM))
        if small:
            raise Inconclusive(
                f"{small} stratum(s) of {names[0]!r} hold fewer than {MIN_STRATUM} units: a "
                f"stratified bootstrap needs at least {MIN_STRATUM} units in every stratum"
            )
        n_clusters = levels[0]
    return Resampling(make_scheme(kind, codes), n_clusters, report)


def shared_codes(frame: Frame, names: Sequence[str]) -> tuple[IntArray, IntArray, int]:
    """Both keys' level codes over the sorted union of their levels, and that union's size.

    Args:
        names: the two keys (e.g. source and target), whose values name levels of one set.

    Returns:
        (first, second, L): two (n,) code arrays in one code space, and L.
    """
    first, second = frame.keys(names[0]), frame.keys(names[1])
    levels = sorted(set(first) | set(second))
    index = {level: code for code, level in enumerate(levels)}
    return (
        np.array([index[v] for v in first], dtype=np.int64),
        np.array([index[v] for v in second], dtype=np.int64),
        len(levels),
    )


def _shared(frame: Frame, names: Sequence[str], report: BootstrapReport) -> Resampling:
    """The shared scheme: one multiplicity per level of the union of both keys."""
    first, second, count = shared_codes(frame, names)
    if count < MIN_CLUSTERS:
        raise Inconclusive(
            f"{count} level{'s' if count != 1 else ''} shared by {names[0]!r} and "
            f"{names[1]!r}: a shared bootstrap needs at least {MIN_CLUSTERS}"
        )
    return Resampling(make_scheme("shared", [first, second]), count, report)


def crossing_key(frame: Frame, key: str, codes: IntArray) -> tuple[str, int] | None:
    """The first other unit key that crosses `key`, with its count of recurring levels.

    Another key crosses the cluster key when at least `MIN_CLUSTERS` of its
    levels each occur in two or more clusters (a source paired with several
    targets): units in different clusters that share such a level are
    correlated, which a one-way cluster bootstrap ignores. A key with fewer
    recurring levels is taken as a fixed factor, or nested in the clusters.

    Args:
        codes: (n,) the cluster key's level codes over the frame's units.
    """
    clusters = int(codes.max()) + 1
    for name in frame.unit:
        if name == key:
            continue
        other = frame.codes(name)
        cells = np.unique(other * clusters + codes)
        per_level = np.bincount(cells // clusters)
        recurring = int(np.count_nonzero(per_level >= 2))
        if recurring >= MIN_CLUSTERS:
            return name, recurring
    return None


#: Where `checked` notes each bootstrap while `recording_bootstraps` is active.
_RECORDED: ContextVar[list[tuple[str, BootstrapResult]] | None] = ContextVar(
    "recorded_bootstraps", default=None
)


@contextmanager
def recording_bootstraps() -> Iterator[list[tuple[str, BootstrapResult]]]:
    """Collect ``(what, result)`` of every bootstrap `checked` sees in this context.

    A verdict does not store its draws; the dashboard re-runs the (deterministic)
    evaluation inside this context to draw the bootstrap distribution.
    """
    recorded: list[tuple[str, BootstrapResult]] = []
    token = _RECORDED.set(recorded)
    try:
        yield recorded
    finally:
        _RECORDED.reset(token)


def checked(result: BootstrapResult, what: str) -> BootstrapResult:
    """Refuse an interval built on mostly undefined draws, or an undefined BCa interval."""
    _record(result, what)
    _require_defined_draws(result, what)
    _require_finite_interval(result, what)
    return result


def _record(result: BootstrapResult, what: str) -> None:
    recorded = _RECORDED.get()
    if recorded is not None:
        recorded.append((what, result))


def _require_defined_draws(result: BootstrapResult, what: str) -> None:
    if result.n_degenerate > MAX_DEGENERATE_FRACTION * result.n_boot:
        raise Inconclusive(
            f"{what} is undefined in {result.n_degenerate} of {result.n_boot} bootstrap draws "
            "(too little variation in the resamples)"
        )


def _require_finite_interval(result: BootstrapResult, what: str) -> None:
    if finite(result.ci[0]) is None or finite(result.ci[1]) is None:
        raise Inconclusive(
            f"the {result.method} interval of {what} is undefined (the estimate lies outside "
            "the bootstrap distribution); try interval: percentile"
        )


@dataclass(frozen=True, eq=False)
class ReportedInterval:
    """The interval a verdict reports, from a bootstrap result, the scheme and n.

    Attributes:
        ci: (low, high) at the bootstrap's level.
        p: two-sided p-value of the bootstrap's null by the same method.
        method: which interval (`schemas.verdicts.IntervalName`).
        df: the t quantile's degrees of freedom (t, cluster_t); None otherwise.
        bootstrap: the scheme's bootstrap report with `interval` = method.
        entry: ``tests["bootstrap"]``: the bootstrap's n_degenerate and
            standard_error, the interval and df, and the parts of a combined one.
    """

    ci: tuple[float, float]
    p: float
    method: IntervalName
    df: int | None
    bootstrap: BootstrapReport
    entry: dict[str, Any]

    def record(self, report: Report) -> None:
        """Put ci, p_boot, the bootstrap report and tests["bootstrap"] on the report, and
        a warning where draws with an undefined statistic were left out of the interval
        (no draw is dropped silently)."""
        report.ci, report.p_boot, report.bootstrap = self.ci, self.p, self.bootstrap
        report.tests["bootstrap"] = self.entry
        dropped = int(self.entry.get("n_degenerate") or 0)
        if dropped:
            warning = (
                f"bootstrap: {dropped} of {self.bootstrap.n_boot} draws had an undefined "
                "statistic (no variation in the resample) and are left out of the interval "
                f"(refused above {MAX_DEGENERATE_FRACTION:g} of the draws)"
            )
            report.warnings = tuple(dict.fromkeys((*report.warnings, warning)))


def _t_p(estimate: float, standard_error: float, df: float, null: float) -> float:
    shift = estimate - null
    if standard_error > 0.0:
        return float(min(1.0, 2.0 * stats.t.sf(abs(shift) / standard_error, df)))
    return 1.0 if shift == 0.0 else 0.0


def _clip(ci: tuple[float, float], support: tuple[float, float] | None) -> tuple[float, float]:
    if support is None:
        return ci
    low, high = support
    return (min(max(ci[0], low), high), max(min(ci[1], high), low))


#: How close to +-1 a correlation is taken before its Fisher z (atanh is infinite at 1).
_FISHER_EDGE = 1.0 - 1e-12


def _fisher(r: float, standard_error: float) -> tuple[float, float]:
    """Fisher's z of a correlation and its standard error by the delta method,
    se / (1 - r^2); r clipped to within `_FISHER_EDGE` of +-1."""
    r = min(max(r, -_FISHER_EDGE), _FISHER_EDGE)
    return math.atanh(r), standard_error / (1.0 - r * r)


def reported_interval(
    result: BootstrapResult,
    scheme: Resampling,
    *,
    mean_of: FloatArray | None = None,
    support: tuple[float, float] | None = None,
    crossed: BootstrapResult | None = None,
    fisher_z: bool = False,
) -> ReportedInterval:
    """The interval to report for `result` under `scheme` (rules in the module docstring).

    Args:
        result: the bootstrap under ``scheme.scheme`` (its level and null are used).
        scheme: from `resampling`; n is ``scheme.scheme.n_units``.
        mean_of: (n,) the per-unit values when the statistic is their plain
            mean (a contrast's differences, flatness's curve Spearmans): an iid
            scheme below `T_INTERVAL_BELOW` units then reports their t interval.
        support: the statistic's range, e.g. (-1, 1) for a correlation; a t
            interval is clipped to it.
        crossed: the same statistic bootstrapped under ``scheme.crossed``;
            required exactly when that is set.
        fisher_z: the statistic is a correlation: a cluster t interval is built
            on Fisher's z scale and mapped back (module docstring).

    Raises:
        ValueError: `crossed` given without ``scheme.crossed``, or missing with it.
    """
    if (crossed is None) != (scheme.crossed is None):
        raise ValueError(
            "crossed: give the bootstrap under scheme.crossed exactly when the scheme has one"
        )
    n = scheme.scheme.n_units
    level, null, estimate = result.level, result.null, result.estimate
    entry: dict[str, Any] = bootstrap_entry(result)
    interval: TInterval
    method: IntervalName
    if scheme.scheme.kind == "cluster":
        g = scheme.scheme.n_levels[0]
        se = finite(result.standard_error * math.sqrt(g / (g - 1.0))) or 0.0
        df, method = g - 1, "cluster_t"
        if fisher_z:
            z, se_z = _fisher(estimate, se)
            interval = t_interval(z, se_z, df, level=level)
            ci = _clip((math.tanh(interval.low), math.tanh(interval.high)), support)
            p = _t_p(z, se_z, df, _fisher(null, 0.0)[0])
        else:
            interval = t_interval(estimate, se, df, level=level)
            ci = _clip((interval.low, interval.high), support)
            p = _t_p(estimate, se, df, null)
        entry["cluster_t"] = {"ci": list(ci), "df": df, "p": p, "standard_error": se}
        if fisher_z:
            entry["cluster_t"].update(scale="fisher_z", standard_error_z=se_z)
        if crossed is not None:
            assert scheme.crossed_keys is not None
            entry["crossed"] = {
                "keys": list(scheme.crossed_keys),
                "ci": [finite(crossed.ci[0]), finite(crossed.ci[1])],
                "p_boot": finite(crossed.p_boot),
                **bootstrap_entry(crossed),
            }
            ci = (min(ci[0], crossed.ci[0]), max(ci[1], crossed.ci[1]))
            p, method = max(p, crossed.p_boot), "cluster_t_and_crossed"
    elif scheme.scheme.kind == "iid" and mean_of is not None and n < T_INTERVAL_BELOW:
        interval = mean_t_interval(mean_of, level=level)
        df, method = n - 1, "t"
        ci = _clip((interval.low, interval.high), support)
        p = _t_p(float(np.mean(mean_of)), interval.standard_error or 0.0, df, null)
    else:
        ci, p, df, method = result.ci, result.p_boot, None, result.method
    entry.update(interval=method, df=df, p_bootstrap=finite(result.p_boot))
    report = scheme.report.model_copy(update={"interval": method})
    return ReportedInterval((float(ci[0]), float(ci[1])), float(p), method, df, report, entry)


def bootstrap_interval(
    spec: ClaimBase,
    scheme: Resampling,
    run: Callable[[ResamplingScheme, BootstrapOptions], BootstrapResult],
    *,
    what: str,
    mean_of: FloatArray | None = None,
    support: tuple[float, float] | None = None,
    null: float = 0.0,
    fisher_z: bool = False,
) -> tuple[BootstrapResult, ReportedInterval]:
    """Bootstrap a statistic under the claim's scheme and report its interval.

    Runs ``run(scheme.scheme, options(spec, null=null))`` (and, for a cluster
    scheme on a crossed design, ``run(scheme.crossed, ...)`` from a fresh
    generator of the same seed), refuses mostly undefined draws and an
    undefined bootstrap interval that would be reported, and returns the
    bootstrap with `reported_interval` of it.

    Args:
        run: bootstraps the statistic: (scheme, options) -> BootstrapResult.
        what: the statistic in words, for the reasons of an inconclusive.
        mean_of, support, fisher_z: as `reported_interval`.
        null: the value p is computed for.

    Raises:
        Inconclusive: the draws or the interval are undefined.
    """
    result = run(scheme.scheme, options(spec, null=null))
    _record(result, what)
    _require_defined_draws(result, what)
    crossed = None
    if scheme.crossed is not None:
        crossed = run(scheme.crossed, options(spec, null=null))
        _record(crossed, f"{what} under the crossed scheme")
        _require_defined_draws(crossed, f"{what} under the crossed scheme")
        _require_finite_interval(crossed, f"{what} under the crossed scheme")
    reported = reported_interval(
        result, scheme, mean_of=mean_of, support=support, crossed=crossed, fisher_z=fisher_z
    )
    if reported.method in ("percentile", "bca"):
        _require_finite_interval(result, what)
    return result, reported


def bootstrap_entry(result: BootstrapResult) -> dict[str, float | int | None]:
    return {
        "n_degenerate": int(result.n_degenerate),
        "standard_error": finite(result.standard_error),
    }


def rng(spec: ClaimBase) -> np.random.Generator:
    """A fresh generator seeded by the claim's seed: every bootstrap starts from the same draws."""
    return np.random.default_rng(spec.seed)


def options(spec: ClaimBase, *, null: float = 0.0) -> BootstrapOptions:
    """The claim's bootstrap: its n_boot, a fresh `rng(spec)`, its interval, level 1 - alpha.

    Args:
        null: the value `p_boot` tests (a beats_baseline claim's margin).
    """
    return BootstrapOptions(
        rng=rng(spec),
        n_boot=spec.n_boot,
        method=spec.bootstrap.interval,
        level=1.0 - spec.alpha,
        null=null,
    )


def point_correlation(x: FloatArray, y: FloatArray, kind: str) -> float | None:
    """corr(x, y) at unit weights, as the bootstrap computes it; None when undefined."""
    if x.shape[0] < 2:
        return None
    weights = np.ones((1, x.shape[0]))
    if kind == "spearman":
        values = weighted_spearman(x, y, weights).values
    else:
        values = weighted_pearson(x, y, weights).values
    return finite(values[0])


def correlation_power(n: int, alpha: float) -> PowerReport:
    effect = minimum_detectable_correlation(n, alpha=alpha).effect if n >= 4 else None
    return PowerReport(
        mde=finite(effect),
        note=(
            f"minimum detectable correlation at n = {n} independent units "
            f"(80% power, two-sided alpha = {alpha:g})"
        ),
    )
