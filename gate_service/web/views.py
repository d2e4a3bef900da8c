"""What the pages show, computed from the service's verdicts: rows, formatted numbers,
pass regions, and the cached plots.

Plot cache. A plot is cached in-process (LRU) under a hash of what it draws:
the histogram under its *verdict hash*, the sha256 of the verdict's canonical
JSON without the fields that depend on the moment (`stale`, `family`, and the positive
controls' `control` with what it changed, `controls.as_evaluated`); that hash
names one stored evaluation (its spec, data and time), whose draws never change.
A stale verdict is not recomputed at all (its data are gone). The forest plot is
cached under the hash of its rows (each row's verdict hash, staleness, verdict as shown
and pass region), so it is redrawn exactly when a plotted verdict changes.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from schemas import ClaimSpec, Verdict

from ..db.engine import Database
from ..hashing import content_hash
from ..verdicts import service, units_needed
from ..verdicts.controls import as_evaluated
from .distribution import recompute
from .plots import (
    ForestRow,
    LruCache,
    Region,
    forest_svg,
    histogram_svg,
    note_svg,
)

VERDICTS = ("pass", "fail", "inconclusive", "descriptive", "interim")
SORT_KEYS = ("name", "experiment", "kind", "verdict", "estimate", "mde", "units", "stale")
INF = math.inf

FOREST_CACHE: LruCache[str] = LruCache(64)
HISTOGRAM_CACHE: LruCache[str] = LruCache(256)


# ---------------------------------------------------------------- numbers


def _minus(text: str) -> str:
    return text.replace("-", "\u2212")


def signed(value: float | None, digits: int = 3) -> str:
    """``+0.067`` / ``−0.113`` (a true minus sign); an em dash for no value."""
    if value is None:
        return "\u2014"
    return _minus(f"{value:+.{digits}f}")


def plain(value: float | None, digits: int = 3) -> str:
    if value is None:
        return "\u2014"
    return _minus(f"{value:.{digits}f}")


def ci_text(ci: Sequence[float] | None) -> str:
    if ci is None:
        return "\u2014"
    return f"[{signed(ci[0])}, {signed(ci[1])}]"


def p_text(value: float | None) -> str:
    if value is None:
        return "\u2014"
    return _minus(f"{value:.2g}" if value >= 1e-4 else f"{value:.1e}")


def value_text(key: str, value: Any) -> str:
    """A test statistic, p-value, count or flag as a table shows it."""
    if value is None:
        return "\u2014"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if key == "p" or key.startswith("p_") or key.endswith("_p"):
            return p_text(value)
        return _minus(f"{value:.4g}")
    if isinstance(value, str):
        return value
    if isinstance(value, list | tuple) and len(value) <= 4 and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in value
    ):
        return "[" + ", ".join(value_text(key, v) for v in value) + "]"
    return json.dumps(value)


def is_compact(value: Any) -> bool:
    """Short enough for one table cell (else it goes in a collapsed block)."""
    return len(value_text("", value)) <= 60


# ---------------------------------------------------------------- rules


def pass_region(spec: ClaimSpec | None) -> tuple[Region, ...]:
    """The x ranges a claim's whole interval must lie in to pass (empty: no such rule)."""
    if spec is None:
        return ()
    kind = spec.kind
    if kind == "beats_baseline":
        margin = float(getattr(spec, "margin", 0.0))
        return ((margin, INF),)
    if kind in ("association", "contrast", "best_of"):
        direction = getattr(spec, "direction", "nonzero")
        if direction in ("positive", "greater"):
            return ((0.0, INF),)
        if direction in ("negative", "less"):
            return ((-INF, 0.0),)
        return ((-INF, 0.0), (0.0, INF))
    if kind == "flatness":
        return ((0.0, INF),)
    return ()


def pass_rule(spec: ClaimSpec | None) -> str:
    """The pass rule of the interval in words."""
    regions = pass_region(spec)
    if not regions:
        return "this kind is not decided by an interval"
    if len(regions) == 2:
        return "passes when the interval excludes 0 (lies wholly on one side)"
    low, high = regions[0]
    if high == INF:
        return f"passes when the interval lies wholly above {signed(low)}"
    return f"passes when the interval lies wholly below {signed(high)}"


def verdict_hash(verdict: Verdict) -> str:
    """The identity of one stored evaluation (see the module docstring)."""
    evaluated = as_evaluated(verdict)  # the positive controls' overlay taken off
    return content_hash(evaluated.model_dump(mode="json", exclude={"stale", "family", "control"}))


# ---------------------------------------------------------------- dashboard


@dataclass(frozen=True)
class Row:
    """One claim of the dashboard table, formatted."""

    verdict: Verdict
    spec: ClaimSpec | None
    strongest: str
    units: str
    mde: str

    @property
    def name(self) -> str:
        return self.verdict.claim

    @property
    def plotted(self) -> bool:
        return self.verdict.estimate is not None and self.verdict.ci is not None


def _strongest(verdict: Verdict) -> str:
    name = verdict.strongest_baseline
    if name is None:
        return "\u2014"
    for baseline in verdict.baselines:
        if baseline.name == name and baseline.value is not None:
            return f"{name} ({plain(baseline.value)})"
    return name


def units_text(verdict: Verdict) -> str:
    return f"{verdict.n_units:,}"


def clusters_text(verdict: Verdict) -> str:
    return "" if verdict.n_clusters is None else f"{verdict.n_clusters} clusters"


def row(verdict: Verdict, spec: ClaimSpec | None) -> Row:
    mde = verdict.power.mde if verdict.power is not None else None
    return Row(verdict, spec, _strongest(verdict), units_text(verdict), plain(mde))


def _sort_value(item: Row, key: str) -> tuple[int, Any]:
    v = item.verdict
    value: Any
    if key == "verdict":
        value = VERDICTS.index(v.verdict) if v.verdict in VERDICTS else len(VERDICTS)
    elif key == "estimate":
        value = v.estimate
    elif key == "mde":
        value = v.power.mde if v.power is not None else None
    elif key == "units":
        value = v.n_units
    elif key == "stale":
        value = int(v.stale)
    elif key in ("experiment", "kind"):
        value = (getattr(v, key) or "", v.claim)
    else:
        value = v.claim
    return (1, 0) if value is None else (0, value)


def sort_rows(rows: Iterable[Row], key: str, descending: bool) -> list[Row]:
    """Rows by `key`; rows without a value come last either way."""
    present = [r for r in rows if _sort_value(r, key)[0] == 0]
    missing = [r for r in rows if _sort_value(r, key)[0] == 1]
    present.sort(key=lambda r: _sort_value(r, key)[1], reverse=descending)
    return present + sorted(missing, key=lambda r: r.name)


#: Metrics on the correlation scale, -1 to 1 (the forest plot's shared panel).
CORRELATION_METRICS = frozenset({"spearman", "pearson", "mean_within_curve_spearman"})


def scale(verdict: Verdict, spec: ClaimSpec | None) -> str:
    """What a verdict's estimate measures, in words: the forest plot gives each scale its
    own panel (a correlation and a 0.01 difference in success on one axis hide the
    latter). A difference is in its outcome's units, so each outcome has its own."""
    metric = verdict.metric.name if verdict.metric is not None else ""
    if metric in CORRELATION_METRICS:
        if verdict.kind == "beats_baseline":
            return "correlation gap (claim \u2212 baseline)"
        return "correlation"
    if metric in ("mean_difference", "median_difference"):
        outcome = getattr(spec, "outcome", None)
        measures = getattr(spec, "measures", None)
        what = outcome or (" \u2212 ".join(measures) if measures else "the outcome")
        return f"{metric.replace('_', ' ')} in {what}"
    return metric.replace("_", " ") or verdict.kind or "estimate"


def forest(rows: Sequence[Row]) -> str | None:
    """The forest plot of the rows with an interval: a panel per `scale`, rows grouped by
    experiment, each group in the rows' order (None: no row has an interval)."""
    plotted = [
        ForestRow(
            name=r.name,
            estimate=float(r.verdict.estimate),  # type: ignore[arg-type]
            ci=(float(r.verdict.ci[0]), float(r.verdict.ci[1])),  # type: ignore[index]
            verdict=r.verdict.verdict,
            pass_region=pass_region(r.spec),
            stale=r.verdict.stale,
            experiment=r.verdict.experiment or "",
            scale=scale(r.verdict, r.spec),
        )
        for r in rows
        if r.plotted
    ]
    if not plotted:
        return None
    key = content_hash(
        [
            [
                verdict_hash(r.verdict),
                r.verdict.stale,
                r.verdict.verdict,
                repr(pass_region(r.spec)),
                scale(r.verdict, r.spec),
            ]
            for r in rows
            if r.plotted
        ]
    )
    return FOREST_CACHE.get(key, lambda: forest_svg(plotted))


# ---------------------------------------------------------------- claim page


@dataclass(frozen=True)
class Statistic:
    key: str
    value: str
    block: str | None = None  # a long value, shown collapsed


@dataclass(frozen=True)
class TestEntry:
    test: str
    statistics: list[Statistic]


def test_entries(tests: Mapping[str, Any]) -> list[TestEntry]:
    """Every test of a verdict with its statistics, in the verdict's order."""
    out: list[TestEntry] = []
    for name, entry in tests.items():
        if isinstance(entry, Mapping):
            out.append(TestEntry(name, [_statistic(str(k), v) for k, v in entry.items()]))
        else:
            out.append(TestEntry(name, [_statistic("", entry)]))
    return out


def _statistic(key: str, value: Any) -> Statistic:
    if is_compact(value):
        return Statistic(key, value_text(key, value))
    count = len(value) if isinstance(value, Mapping | list | tuple) else 1
    return Statistic(key, f"{count} entries", json.dumps(value, indent=1))


def level_text(level: float) -> str:
    """``95%`` for 0.95."""
    return f"{100.0 * level:g}%"


#: Column titles of the baseline table; a field added to BaselineResult shows by its name.
BASELINE_TITLES = {
    "name": "baseline",
    "value": "metric",
    "gap": "gap (claim \u2212 baseline)",
    "gap_ci": "gap interval",
    "cv": "cross-validation",
    "note": "note",
}


@dataclass(frozen=True)
class BaselineTable:
    columns: list[str]
    titles: list[str]
    rows: list[list[str]]
    strongest: str | None


def baseline_table(verdict: Verdict) -> BaselineTable:
    """Every baseline with every field any of them has (so new fields show up)."""
    dumped = [b.model_dump(mode="json") for b in verdict.baselines]
    columns: list[str] = []
    for item in dumped:
        for key, value in item.items():
            if key not in columns and (value is not None or key == "name"):
                columns.append(key)
    rows = []
    for item in dumped:
        cells = []
        for key in columns:
            value = item.get(key)
            if key.endswith("ci") and isinstance(value, list) and len(value) == 2:
                cells.append(ci_text(value))
            elif isinstance(value, float):
                cells.append(signed(value) if key == "gap" else plain(value))
            else:
                cells.append(value_text(key, value))
        rows.append(cells)
    titles = [BASELINE_TITLES.get(c, c.replace("_", " ")) for c in columns]
    return BaselineTable(columns, titles, rows, verdict.strongest_baseline)


def units_needed_text(verdict: Verdict, spec: ClaimSpec | None) -> str | None:
    """How many independent units (levels per key, for cluster, crossed and shared
    designs) give 80% power at the observed effect, as ``gate check --markdown`` says it
    (`verdicts.units_needed.from_verdict`); None where the verdict has no mde."""
    if verdict.power is None or verdict.power.mde is None:
        return None
    body = verdict.model_dump(mode="json")
    claim = spec.model_dump(mode="json") if spec is not None else {}
    plan = units_needed.from_verdict(body, claim)
    if plan is None:
        if units_needed.observed_effect(body, claim) is None:
            return (
                "no estimate on the claimed side of 0 to plan for: run gate plan CLAIM_FILE "
                "--effect X to size the design at a stated effect"
            )
        return None
    return plan.text()


def histogram_note(verdict: Verdict) -> str | None:
    """Why the page shows no histogram for `verdict` (None: it shows one)."""
    if verdict.ci is None:
        return "this verdict has no bootstrap interval"
    if verdict.stale:
        return (
            "the data changed since this verdict: re-evaluate the claim to see the "
            "distribution of the current data"
        )
    return None


def cached_histogram(verdict: Verdict) -> str | None:
    """The verdict's histogram if it is cached (None: `histogram` must recompute it)."""
    return HISTOGRAM_CACHE.peek(verdict_hash(verdict))


def histogram(
    database: Database,
    spec: ClaimSpec,
    verdict: Verdict,
    evaluator: service.Evaluator = service.IN_PROCESS,
) -> str:
    """The verdict's bootstrap histogram as SVG, cached by verdict hash; where the draws
    cannot be recomputed, an SVG that says why. The draws are recomputed in `evaluator`
    (`distribution.recompute`; its `DrawsStopped` is raised, not cached)."""

    def make() -> str:
        draws = recompute(database, spec, verdict, evaluator)
        if isinstance(draws, str):
            return note_svg(draws)
        assert verdict.ci is not None
        return histogram_svg(
            draws.distribution,
            estimate=float(verdict.estimate if verdict.estimate is not None else 0.0),
            ci=(verdict.ci[0], verdict.ci[1]),
            verdict=verdict.verdict,
            pass_region=pass_region(spec),
            label=f"{draws.what}: {len(draws.distribution):,} bootstrap draws",
        )

    return HISTOGRAM_CACHE.get(verdict_hash(verdict), make)


#: How each reported interval relates to the draws (`BootstrapReport.interval`).
INTERVAL_WORDS = {
    "percentile": "the percentile interval of these draws",
    "bca": "the bias-corrected and accelerated interval of these draws",
    "t": "the t interval of the units (below 50 units a percentile interval under-covers)",
    "cluster_t": "the cluster t interval: estimate \u00b1 t(G \u2212 1) \u00d7 the standard "
    "error of these draws",
    "cluster_t_and_crossed": "the wider of the cluster t interval and the crossed "
    "bootstrap's",
}


def histogram_caption(verdict: Verdict) -> str:
    level = f"{100 * verdict.ci_level:g}%"
    method = verdict.bootstrap.interval if verdict.bootstrap is not None else "percentile"
    words = INTERVAL_WORDS.get(method, f"the {method} interval")
    return (
        f"The coloured band is the reported {level} interval {ci_text(verdict.ci)}, "
        f"{words}; the solid line is the estimate {signed(verdict.estimate)}, the dashed line "
        "0, the green strip under the bars where the whole interval must lie to pass"
    )
