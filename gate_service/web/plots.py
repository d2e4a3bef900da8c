"""Server-side SVG plots of the dashboard (matplotlib, Agg, deterministic).

Deterministic means the same input gives the same bytes: ``svg.hashsalt`` is fixed
(matplotlib otherwise salts its element ids at random) and the metadata carry no
date. Figures are built with the object API (`matplotlib.figure.Figure`, no
pyplot state) under one lock, because `rc_context` changes process-wide settings.

Elements the tests and the page look for carry ids: every plotted interval of the
forest plot is ``<g id="interval-<claim>">``; the histogram's interval is
``<g id="bootstrap-interval">`` and its bars ``<g id="bootstrap-histogram">``.

Colours are Okabe–Ito (colour-blind safe), and each verdict also has its own marker
shape, so colour is never the only cue.
"""

from __future__ import annotations

import io
import math
import threading
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Generic, TypeVar

import numpy as np

if TYPE_CHECKING:  # matplotlib loads on the first plot, not when the service starts
    from matplotlib.figure import Figure

#: Okabe & Ito (2008), "Color Universal Design": the verdict colours.
VERDICT_COLOURS = {
    "pass": "#009E73",  # bluish green
    "fail": "#D55E00",  # vermillion
    "inconclusive": "#E69F00",  # orange
    "descriptive": "#0072B2",  # blue
    "interim": "#999999",  # grey: not decided yet
}
VERDICT_MARKERS = {
    "pass": "o",
    "fail": "s",
    "inconclusive": "D",
    "descriptive": "^",
    "interim": "v",
}
PASS_SHADE = "#009E73"
#: The histogram's pass-region strip, under the bars, as a fraction of their height.
STRIP_FRACTION = 0.06
INK = "#222222"
MUTED = "#6b6b6b"

_STYLE: Any = {
    "svg.hashsalt": "gate-dashboard",
    "svg.fonttype": "none",  # real <text>: selectable, small, rendered by the page's font
    "font.family": "sans-serif",
    "font.sans-serif": ["DejaVu Sans", "Liberation Sans", "Arial", "sans-serif"],
    "font.size": 10,
    "axes.edgecolor": "#888888",
    "axes.linewidth": 0.8,
    "axes.labelcolor": INK,
    "xtick.color": INK,
    "ytick.color": INK,
    "axes.spines.top": False,
    "axes.spines.right": False,
}
_LOCK = threading.Lock()

Region = tuple[float, float]
T = TypeVar("T")


@dataclass(frozen=True)
class ForestRow:
    """One claim of the forest plot.

    Attributes:
        name: the claim (also the id of its interval: ``interval-<name>``).
        estimate: the decided quantity; ci: its interval (both required to plot).
        verdict: pass | fail | inconclusive | descriptive.
        pass_region: the x ranges the whole interval must lie in for a pass
            (``-inf``/``inf`` for open ends); empty where the kind has none.
        stale: drawn hollow, and named so in the label.
        experiment: the claim's experiment; rows are grouped by it within a panel.
        scale: what the estimate measures, in words (e.g. "correlation"): rows of
            different scales go on separate panels, each with its own axis.
    """

    name: str
    estimate: float
    ci: tuple[float, float]
    verdict: str
    pass_region: tuple[Region, ...] = ()
    stale: bool = False
    experiment: str = ""
    scale: str = ""


def forest_panels(rows: Sequence[ForestRow]) -> list[tuple[str, list[tuple[str, list[ForestRow]]]]]:
    """The rows as panels (one per scale, in order of first appearance), each a list of
    experiments (in order of first appearance) with their rows in the given order."""
    panels: dict[str, dict[str, list[ForestRow]]] = {}
    for row in rows:
        panels.setdefault(row.scale, {}).setdefault(row.experiment, []).append(row)
    return [(scale, list(groups.items())) for scale, groups in panels.items()]


def _number(value: float) -> str:
    return f"{value:+.3f}".replace("-", "\u2212")


def _matplotlib() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    return matplotlib


def _new_figure(**options: Any) -> Figure:
    _matplotlib()
    from matplotlib.figure import Figure

    return Figure(**options)


def _svg(figure: Figure) -> str:
    buffer = io.StringIO()
    figure.savefig(buffer, format="svg", metadata={"Date": None}, bbox_inches="tight")
    text = buffer.getvalue()
    # inline in HTML: drop the XML declaration and DOCTYPE before <svg
    return text[text.index("<svg") :]


def _render(draw: Callable[[], Figure]) -> str:
    with _LOCK, _matplotlib().rc_context(_STYLE):
        return _svg(draw())


def _limits(values: Sequence[float], *, include: Sequence[float] = (0.0,)) -> tuple[float, float]:
    low = min([*values, *include])
    high = max([*values, *include])
    span = high - low or 1.0
    return low - 0.08 * span, high + 0.08 * span


def _shade(axes: object, regions: Sequence[Region], y0: float, y1: float, xlim: Region) -> None:
    for low, high in regions:
        left, right = max(low, xlim[0]), min(high, xlim[1])
        if right > left:
            axes.fill_between(  # type: ignore[attr-defined]
                [left, right], y0, y1, color=PASS_SHADE, alpha=0.10, linewidth=0, zorder=0
            )


def _forest_panel(
    axes: Any, groups: list[tuple[str, list[ForestRow]]], scale: str, *, last: bool
) -> None:
    """One panel: a header line per experiment, then its rows, top to bottom."""
    slots: list[tuple[str, ForestRow | None]] = []
    for experiment, members in groups:
        slots.append((experiment, None))
        slots.extend((experiment, row) for row in members)
    n = len(slots)
    values = [v for _, row in slots if row is not None for v in (*row.ci, row.estimate)]
    xlim = _limits(values)
    labels: list[str] = []
    for index, (experiment, row) in enumerate(slots):
        y = n - 1 - index
        if row is None:
            labels.append(experiment or "(no experiment)")
            if index:
                axes.axhline(y + 0.5, color="#c8c8c8", linewidth=0.8, zorder=1)
            continue
        labels.append(f"{row.name}{' (stale)' if row.stale else ''}")
        _shade(axes, row.pass_region, y - 0.45, y + 0.45, xlim)
        colour = VERDICT_COLOURS.get(row.verdict, INK)
        (line,) = axes.plot(
            row.ci, [y, y], color=colour, linewidth=2.4, solid_capstyle="butt", zorder=3
        )
        line.set_gid(f"interval-{row.name}")
        caps = axes.plot(
            row.ci,
            [y, y],
            linestyle="none",
            marker="|",
            markersize=9,
            markeredgewidth=1.6,
            color=colour,
            zorder=3,
        )
        caps[0].set_gid(f"caps-{row.name}")
        points = axes.plot(
            [row.estimate],
            [y],
            linestyle="none",
            marker=VERDICT_MARKERS.get(row.verdict, "o"),
            markersize=7,
            markerfacecolor="white" if row.stale else colour,
            markeredgecolor=colour,
            markeredgewidth=1.4,
            zorder=4,
        )
        points[0].set_gid(f"estimate-{row.name}")
        axes.annotate(
            f"{_number(row.estimate)}  [{_number(row.ci[0])}, {_number(row.ci[1])}]",
            xy=(1.02, y),
            xycoords=("axes fraction", "data"),
            va="center",
            ha="left",
            fontsize=9,
            color=INK,
        )
    axes.axvline(0.0, color=INK, linewidth=0.9, linestyle=(0, (4, 3)), zorder=1)
    axes.set_xlim(*xlim)
    axes.set_ylim(-0.6, n - 0.4)
    axes.set_yticks(range(n), list(reversed(labels)))
    for tick, (_, row) in zip(reversed(axes.get_yticklabels()), slots, strict=True):
        if row is None:  # an experiment's header
            tick.set_fontweight("bold")
            tick.set_color(MUTED)
    axes.tick_params(axis="y", length=0, labelsize=10)
    axes.spines["left"].set_visible(False)
    axes.grid(axis="x", color="#e4e4e4", linewidth=0.6, zorder=0)
    axes.set_axisbelow(True)
    axes.set_title(scale or "estimate", loc="left", fontsize=11, fontweight="bold",
                   color=INK, pad=8)
    if last:
        axes.set_xlabel("estimate and its two-sided interval")


def forest_svg(rows: Sequence[ForestRow], *, width: float = 8.0) -> str:
    """A forest plot: a panel per scale (`ForestRow.scale`), each with its own axis, its
    rows grouped by experiment, top to bottom. Each row's pass region is shaded in its
    band; the zero line is dashed."""
    if not rows:
        raise ValueError("rows must hold at least one claim with an interval")
    panels = forest_panels(rows)

    def draw() -> Figure:
        sizes = [sum(1 + len(m) for _, m in groups) for _, groups in panels]
        figure = _new_figure(
            figsize=(width, 0.9 + 0.42 * sum(sizes) + 0.75 * (len(panels) - 1)),
            layout="constrained",
        )
        engine: Any = figure.get_layout_engine()
        engine.set(h_pad=0.12)  # the panels apart, each title with its own panel
        grid = figure.add_gridspec(len(panels), 1, height_ratios=[s + 1.2 for s in sizes])
        first = None
        for index, (scale, groups) in enumerate(panels):
            axes = figure.add_subplot(grid[index])
            axes.set_gid(f"panel-{index}")
            _forest_panel(axes, groups, scale, last=index == len(panels) - 1)
            first = first or axes
        assert first is not None
        handles = [
            first.plot(
                [],
                [],
                linestyle="-",
                marker=VERDICT_MARKERS[v],
                color=VERDICT_COLOURS[v],
                label=v,
            )[0]
            for v in ("pass", "fail", "inconclusive", "interim")
            if any(r.verdict == v for r in rows)
        ]
        if handles:
            figure.legend(
                handles=handles,
                loc="outside upper center",
                ncol=len(handles),
                frameon=False,
                fontsize=9,
            )
        return figure

    return _render(draw)


def histogram_svg(
    distribution: np.ndarray,
    *,
    estimate: float,
    ci: tuple[float, float],
    verdict: str,
    pass_region: Sequence[Region] = (),
    label: str = "bootstrap draws",
    width: float = 9.0,
) -> str:
    """The bootstrap distribution (B,) as a histogram, the interval as a band and ticks,
    the estimate as a solid line and 0 dashed; NaN draws are left out."""
    draws = np.asarray(distribution, dtype=np.float64)
    draws = draws[np.isfinite(draws)]
    if draws.shape[0] == 0:
        raise ValueError("distribution must hold at least one finite draw")

    def draw() -> Figure:
        figure = _new_figure(figsize=(width, 2.9))
        axes = figure.add_subplot()
        colour = VERDICT_COLOURS.get(verdict, INK)
        xlim = _limits([float(draws.min()), float(draws.max()), *ci, estimate])
        bins = int(min(60, max(10, math.sqrt(draws.shape[0]))))
        counts, edges = np.histogram(draws, bins=bins, range=xlim)
        top = float(counts.max()) * 1.18 or 1.0
        # The pass region is a strip under the bars and the interval a band over them,
        # never on top of each other: a translucent orange band over a green region
        # read as olive, neither colour.
        strip = -STRIP_FRACTION * top
        for low, high in pass_region:
            left, right = max(low, xlim[0]), min(high, xlim[1])
            if right > left:
                region = axes.fill_between(
                    [left, right], strip, 0.0, color=PASS_SHADE, alpha=0.45, linewidth=0,
                    zorder=1,
                )
                region.set_gid("pass-region")
        bars = axes.bar(
            edges[:-1],
            counts,
            width=np.diff(edges),
            align="edge",
            color="#9a9a9a",
            edgecolor="white",
            linewidth=0.4,
            zorder=2,
        )
        for bar in bars:
            bar.set_gid("bootstrap-histogram")
        band = axes.fill_between(
            list(ci), 0.0, top, color=colour, alpha=0.16, linewidth=0, zorder=0
        )
        band.set_gid("bootstrap-interval")
        for end in ci:
            axes.plot([end, end], [0.0, top], color=colour, linewidth=1.6, zorder=3)
        axes.plot([estimate, estimate], [0.0, top], color=INK, linewidth=1.6, zorder=4)
        (zero,) = axes.plot(
            [0.0, 0.0], [strip, top], color=INK, linewidth=0.9, linestyle=(0, (4, 3)), zorder=3
        )
        zero.set_gid("zero-line")
        for end, align, name in ((ci[0], "right", "low"), (ci[1], "left", "high")):
            # above the plot, each reading away from the band: clear of the zero line
            # (clipped to the axes) and of each other however narrow the interval
            tag = axes.annotate(
                _number(end),
                xy=(end, 1.0),
                xycoords=("data", "axes fraction"),
                xytext=(-2 if align == "right" else 2, 3),
                textcoords="offset points",
                ha=align,
                va="bottom",
                fontsize=9,
                color=colour,
            )
            tag.set_gid(f"ci-label-{name}")
        axes.set_xlim(*xlim)
        axes.set_ylim(strip, top)
        axes.set_ylabel("draws")
        axes.set_xlabel(label)
        axes.spines["left"].set_visible(False)
        axes.tick_params(axis="y", length=0, labelleft=False)
        return figure

    return _render(draw)


def note_svg(text: str, *, width: float = 7.0) -> str:
    """A plot-sized SVG that says why there is no plot."""

    def draw() -> Figure:
        figure = _new_figure(figsize=(width, 0.8))
        figure.text(0.5, 0.5, text, ha="center", va="center", color=MUTED, wrap=True)
        return figure

    return _render(draw)


class LruCache(Generic[T]):
    """An in-process LRU by key (the plots: keyed by verdict hash, see `web.views`)."""

    def __init__(self, size: int = 256) -> None:
        self._size = size
        self._items: OrderedDict[str, T] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: str, make: Callable[[], T]) -> T:
        """The value of `key`, made by `make()` on a miss (outside the lock: one slow
        plot does not block the others; two misses of one key both make it)."""
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return self._items[key]
        value = make()
        with self._lock:
            self._items[key] = value
            self._items.move_to_end(key)
            while len(self._items) > self._size:
                self._items.popitem(last=False)
        return value

    def peek(self, key: str) -> T | None:
        """The value of `key` if it is cached (counts as a use), else None."""
        with self._lock:
            if key not in self._items:
                return None
            self._items.move_to_end(key)
            return self._items[key]

    def clear(self) -> None:
        with self._lock:
            self._items.clear()

    def __len__(self) -> int:
        return len(self._items)
