"""The plots and helpers of the dashboard, without a server."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from gate_service.web.negotiation import prefers_html
from gate_service.web.plots import (
    VERDICT_COLOURS,
    ForestRow,
    LruCache,
    forest_panels,
    forest_svg,
    histogram_svg,
)
from gate_service.web.render import safe_next
from gate_service.web.views import ci_text, pass_region, pass_rule, signed
from schemas import ClaimEnvelope, ClaimSpec

INF = math.inf
ROWS = [
    ForestRow("a-pass", 0.3, (0.1, 0.5), "pass", ((0.0, INF),)),
    ForestRow("b-fail", -0.05, (-0.2, 0.1), "fail", ((-INF, 0.0),), stale=True),
    ForestRow("c-inconclusive", 0.0, (-0.4, 0.4), "inconclusive", ((-INF, 0.0), (0.0, INF))),
]


def test_the_forest_plot_is_deterministic_with_one_interval_per_row() -> None:
    first = forest_svg(ROWS)
    assert first == forest_svg(ROWS)  # the same bytes: hash salt fixed, no date
    assert first.startswith("<svg") and "<dc:date>" not in first
    assert re.findall(r'<g id="interval-([^"]+)"', first) == [r.name for r in ROWS]
    assert re.findall(r'<g id="estimate-([^"]+)"', first) == [r.name for r in ROWS]
    for row in ROWS:
        assert VERDICT_COLOURS[row.verdict].lower() in first.lower()
    assert "b-fail (stale)" in first
    assert "\u22120.200" in first  # the interval's text, with a true minus sign
    assert forest_svg(ROWS[:2]) != first
    with pytest.raises(ValueError, match="at least one claim"):
        forest_svg([])


def test_the_forest_plot_puts_each_scale_on_its_own_panel_grouped_by_experiment() -> None:
    rows = [
        ForestRow("r1", 0.3, (0.1, 0.5), "pass", experiment="e2", scale="correlation"),
        ForestRow("d1", 0.009, (-0.002, 0.02), "inconclusive", experiment="e3",
                  scale="mean difference in success"),
        ForestRow("r2", -0.4, (-0.6, -0.2), "pass", experiment="e1", scale="correlation"),
        ForestRow("r3", 0.2, (-0.1, 0.5), "fail", experiment="e2", scale="correlation"),
    ]
    panels = forest_panels(rows)
    assert [(s, [(e, [r.name for r in m]) for e, m in g]) for s, g in panels] == [
        ("correlation", [("e2", ["r1", "r3"]), ("e1", ["r2"])]),
        ("mean difference in success", [("e3", ["d1"])]),
    ]
    svg = forest_svg(rows)
    assert re.findall(r'<g id="interval-([^"]+)"', svg) == ["r1", "r3", "r2", "d1"]
    assert svg.count('<g id="panel-') == 2
    for text in ("correlation", "mean difference in success", "e1", "e2", "e3"):
        assert f"{text}</text>" in svg, text


def test_the_histogram_marks_the_interval_and_leaves_out_nan_draws() -> None:
    draws = np.random.default_rng(0).normal(0.2, 0.05, 2000)
    svg = histogram_svg(draws, estimate=0.2, ci=(0.1, 0.3), verdict="pass")
    assert svg == histogram_svg(draws, estimate=0.2, ci=(0.1, 0.3), verdict="pass")
    assert svg.count('<g id="bootstrap-interval">') == 1
    with_nan = np.concatenate([draws, [np.nan, np.nan]])
    assert histogram_svg(with_nan, estimate=0.2, ci=(0.1, 0.3), verdict="pass") == svg
    with pytest.raises(ValueError, match="finite draw"):
        histogram_svg(np.array([np.nan]), estimate=0.0, ci=(0.0, 0.0), verdict="fail")
    # the pass region is drawn (as its own strip) only where the claim has one, and the
    # interval's two labels and the zero line carry ids (the browser test measures them)
    assert 'id="pass-region"' not in svg
    shaded = histogram_svg(draws, estimate=0.2, ci=(0.1, 0.3), verdict="pass",
                           pass_region=((0.0, INF),))
    assert shaded.count('<g id="pass-region">') == 1
    for gid in ("zero-line", "ci-label-low", "ci-label-high"):
        assert shaded.count(f'<g id="{gid}">') == 1, gid


def test_the_cache_keeps_the_most_recent_and_makes_each_key_once() -> None:
    made: list[str] = []

    def make(key: str) -> str:
        made.append(key)
        return key.upper()

    cache: LruCache[str] = LruCache(size=2)
    assert cache.get("a", lambda: make("a")) == "A"
    assert cache.get("a", lambda: make("a")) == "A"
    cache.get("b", lambda: make("b"))
    cache.get("a", lambda: make("a"))  # a is now the most recent
    cache.get("c", lambda: make("c"))  # evicts b
    cache.get("a", lambda: make("a"))
    cache.get("b", lambda: make("b"))
    assert made == ["a", "b", "c", "b"] and len(cache) == 2


@pytest.mark.parametrize(
    ("accept", "html"),
    [
        ("text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8", True),  # Chromium
        ("text/html", True),
        ("*/*", False),
        (None, False),
        ("application/json", False),
        ("application/json, text/html;q=0.9", False),
        ("text/html;q=0, */*", False),
        ("text/html, application/json", True),
    ],
)
def test_pages_go_to_requests_that_prefer_html(accept: str | None, html: bool) -> None:
    assert prefers_html(accept) is html


def test_login_returns_only_to_local_paths() -> None:
    assert safe_next("/claims/x?a=1") == "/claims/x?a=1"
    for target in (None, "", "//evil.example", "https://evil.example/", "/\\evil", "claims"):
        assert safe_next(target) == "/"


def _spec(**fields: object) -> ClaimSpec:
    base = {"name": "c", "experiment": "e", "outcome": "y"}
    return ClaimEnvelope.model_validate({"claim": {**base, **fields}}).claim


def test_pass_regions_follow_each_kinds_rule() -> None:
    beats = _spec(
        kind="beats_baseline",
        predictor={"covariate": "d"},
        baselines=["target_prior"],
        margin=0.05,
    )
    assert pass_region(beats) == ((0.05, INF),)
    assert pass_rule(beats) == "passes when the interval lies wholly above +0.050"
    negative = _spec(kind="association", x={"covariate": "d"}, direction="negative")
    assert pass_region(negative) == ((-INF, 0.0),)
    both = _spec(kind="association", x={"covariate": "d"}, direction="nonzero")
    assert pass_region(both) == ((-INF, 0.0), (0.0, INF))
    candidates = [{"model": "ridge", "features": "target"}, {"model": "knn", "features": "target"}]
    best = _spec(kind="best_of", outcome="y", candidates=candidates, direction="negative")
    assert pass_region(best) == ((-INF, 0.0),)
    described = _spec(kind="variance_components", factors=["a", "b"])
    assert pass_region(described) == ()
    assert pass_region(None) == ()
    assert ci_text((-0.157, 0.004)) == "[\u22120.157, +0.004]" and signed(None) == "\u2014"
