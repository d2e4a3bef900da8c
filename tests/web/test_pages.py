"""The pages in-process: what each must show, filters and sorting, content negotiation,
the recomputed bootstrap histogram and its cache, and HTML error pages."""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient

from gate_service.db.engine import Database
from gate_service.verdicts.board import history
from gate_service.verdicts.units_needed import from_verdict, observed_effect
from gate_service.web import views
from gate_service.web.distribution import Draws, recompute
from producers.synthetic import PAIRWISE, SAMEBODY
from schemas import Verdict
from tests.web.data import CLAIMS

Loaded = tuple[Database, dict[str, Any]]


def _rows(html: str) -> list[str]:
    return re.findall(r'<tr data-claim="([^"]+)"', html)


def _badges(html: str) -> list[str]:
    return re.findall(r'<span class="badge [a-z]+" data-verdict="([a-z]+)"', html)


def test_the_dashboard_shows_every_claim_its_counts_and_the_forest_plot(
    pages: TestClient, loaded: Loaded
) -> None:
    _, verdicts = loaded
    answer = pages.get("/")
    assert answer.status_code == 200
    assert answer.headers["content-type"].startswith("text/html")
    html = answer.text
    assert sorted(_rows(html)) == sorted(CLAIMS)
    assert _badges(html) == [verdicts[name]["verdict"] for name in _rows(html)]
    counts = {v: sum(x["verdict"] == v for x in verdicts.values()) for v in views.VERDICTS}
    for verdict, n in counts.items():
        assert re.search(rf'data-count="{verdict}">\s*<div class="n">{n}</div>', html), verdict
    # one interval per claim with a CI; the others are listed, not plotted
    with_ci = sorted(name for name, v in verdicts.items() if v["ci"] is not None)
    assert sorted(re.findall(r'<g id="interval-([^"]+)"', html)) == with_ci
    assert f'data-plotted="{len(with_ci)}"' in html
    unplotted = html[html.index('id="unplotted"') :]
    for name in sorted(set(CLAIMS) - set(with_ci)):
        assert f'href="/claims/{name}"' in unplotted
    for name, spec in CLAIMS.items():
        if "hypothesis" in spec:
            assert spec["hypothesis"] in html.replace("&#39;", "'"), name
    assert "<script" not in html  # no JavaScript anywhere
    # nothing is fetched from elsewhere: every link and source is a local path
    assert re.findall(r'(?:src|href|action)="(?!/|#|data:)([^"]*)"', html) == []


def test_filters_narrow_the_rows_and_sorting_orders_them(
    pages: TestClient, loaded: Loaded
) -> None:
    _, verdicts = loaded
    passing = sorted(n for n, v in verdicts.items() if v["verdict"] == "pass")
    assert sorted(_rows(pages.get("/?verdict=pass").text)) == passing
    on_pairwise = sorted(n for n, s in CLAIMS.items() if s["experiment"] == PAIRWISE)
    assert sorted(_rows(pages.get(f"/?experiment={PAIRWISE}").text)) == on_pairwise
    assert _rows(pages.get("/?stale=true").text) == []
    # an empty select is no filter
    assert sorted(_rows(pages.get("/?experiment=&verdict=&stale=").text)) == sorted(CLAIMS)

    html = pages.get("/?sort=estimate&order=desc").text
    with_estimate = [n for n in _rows(html) if verdicts[n]["estimate"] is not None]
    estimates = [verdicts[n]["estimate"] for n in with_estimate]
    assert estimates == sorted(estimates, reverse=True)
    assert with_estimate == _rows(html)[: len(with_estimate)]  # no value: last
    # the forest plot: a panel per scale, rows grouped by experiment, each group in the
    # table's order
    plotted = re.findall(r'<g id="interval-([^"]+)"', html)
    in_table = [n for n in _rows(html) if verdicts[n]["ci"] is not None]
    database = loaded[0]
    from gate_service.verdicts import service

    def scale(name: str) -> str:
        verdict = Verdict.model_validate(verdicts[name])
        return views.scale(verdict, service.get_claim(database, name).spec)

    panels: dict[str, dict[str, list[str]]] = {}
    for name in in_table:
        group = panels.setdefault(scale(name), {})
        group.setdefault(verdicts[name]["experiment"], []).append(name)
    assert plotted == [n for g in panels.values() for names in g.values() for n in names]
    assert set(panels) >= {"correlation", "mean difference in success_fewshot"}
    assert html.count('<g id="panel-') == len(panels) >= 3

    ascending = _rows(pages.get("/?sort=name").text)
    assert ascending == sorted(CLAIMS)


@pytest.mark.parametrize(
    ("query", "named"),
    [("?colour=red", "colour"), ("?verdict=maybe", "verdict"), ("?sort=height", "sort")],
)
def test_a_bad_query_is_a_422_page_naming_it(pages: TestClient, query: str, named: str) -> None:
    answer = pages.get("/" + query)
    assert answer.status_code == 422
    assert answer.headers["content-type"].startswith("text/html")
    assert named in answer.text


def test_the_claim_page_shows_spec_verdict_tests_baselines_power_and_history(
    pages: TestClient, loaded: Loaded
) -> None:
    _, verdicts = loaded
    name = "distance-beats-target-prior"
    verdict = verdicts[name]
    html = pages.get(f"/claims/{name}").text
    assert "kind: beats_baseline" in html and "outcome: transfer_gain" in html  # the YAML
    assert verdict["reason"].replace("'", "&#39;") in html
    assert f'data-verdict="{verdict["verdict"]}"' in html
    baselines = html[html.index('id="baselines"') : html.index('id="tests"')]
    for baseline in verdict["baselines"]:
        assert f"<td>{baseline['name']}" in baselines
    assert "gap (claim \u2212 baseline)" in baselines  # a field of BaselineResult shows up
    tests = html[html.index('id="tests"') :]
    for test in verdict["tests"]:
        assert f"<strong>{test}</strong>" in tests
    power = verdict["power"]
    assert power["note"].replace("'", "&#39;") in html
    assert views.plain(power["mde"]) in html
    assert f'src="/claims/{name}/bootstrap.svg"' in html
    table = html[html.index('id="history"') :]
    assert table.count("<tr><td>") == len(history(loaded[0], name)) == 1


def test_the_claim_page_says_the_units_needed_as_gate_check_markdown_does(
    pages: TestClient, loaded: Loaded
) -> None:
    database, verdicts = loaded
    from gate_service.cli.check_report import _with_units_needed
    from gate_service.verdicts import service

    shown = refused = simulated = 0
    for name, verdict in verdicts.items():
        html = pages.get(f"/claims/{name}").text
        spec = service.get_claim(database, name).spec.model_dump(mode="json")
        plan = from_verdict(verdict, spec)
        if verdict["power"] is None or verdict["power"]["mde"] is None:
            assert 'id="units-needed"' not in html, name
            continue
        if plan is None:  # e.g. the wrong-sign claim: nothing on its side to plan for
            if observed_effect(verdict, spec) is None:
                assert "no estimate on the claimed side of 0 to plan for" in html, name
                refused += 1
            continue
        shown += 1
        simulated += plan.needed.method == "simulation"
        found = re.search(r'<dd id="units-needed">([^<]*)</dd>', html)
        assert found is not None, name
        assert found.group(1) == plan.text()  # the same sentence gate check --markdown adds
        assert f"Units needed: {plan.text()}." in _with_units_needed("", verdict, spec)
        assert re.fullmatch(
            r"80% power at an effect of [0-9.e-]+ needs (more than )?[0-9,]+ "
            r"(independent units|levels of each of [a-z, _]+|entities \(each in both roles: "
            r"[a-z, _]+\)) \(now [0-9,]+\) \[[a-z_]+\]",
            plan.text(),
        ), plan.text()
    # the iid paired contrast: 10 seeds, the paired t formula (tests/stats checks its values)
    same = verdicts["same-body-beats-cross-body"]
    assert from_verdict(same, {"direction": "greater"}).needed.method == "paired_t"  # type: ignore[union-attr]
    assert shown >= 3 and refused >= 1
    # a correlation under a crossed or shared scheme: simulated, where no formula holds
    assert simulated >= 1


def test_the_claim_page_of_a_claim_without_interval_says_so(pages: TestClient) -> None:
    html = pages.get("/claims/transfer-gain-variance").text
    assert 'data-verdict="descriptive"' in html
    assert "this verdict has no bootstrap interval" in html
    assert "bootstrap.svg" not in html


def test_pages_and_json_share_paths_by_accept_header(pages: TestClient) -> None:
    for path in (f"/claims/{next(iter(CLAIMS))}", f"/experiments/{PAIRWISE}"):
        page = pages.get(path)
        assert page.headers["content-type"].startswith("text/html")
        for accept in ("*/*", "application/json", "text/html;q=0.5,application/json"):
            data = pages.get(path, headers={"accept": accept})
            assert data.headers["content-type"] == "application/json", accept
            assert data.json()
    # the API's own 404 stays JSON; the page's is HTML
    assert pages.get("/claims/none", headers={"accept": "*/*"}).json()["detail"]
    missing = pages.get("/claims/none")
    assert missing.status_code == 404 and "is not registered" in missing.text
    assert missing.headers["content-type"].startswith("text/html")


def test_the_histogram_is_the_verdicts_own_bootstrap_recomputed_and_cached(
    pages: TestClient, loaded: Loaded
) -> None:
    database, verdicts = loaded
    name = "pairwise-law-distance"
    verdict = Verdict.model_validate(verdicts[name])
    from gate_service.verdicts import service

    spec = service.get_claim(database, name).spec
    draws = recompute(database, spec, verdict)
    assert isinstance(draws, Draws) and draws.distribution.shape == (verdict.bootstrap.n_boot,)  # type: ignore[union-attr]
    finite = draws.distribution[np.isfinite(draws.distribution)]
    # the stored interval is the percentile interval of exactly these draws, at the level
    # its look was tested at (gate_service.verdicts.sequential: look 1 of an open-ended claim)
    assert verdict.ci is not None and verdict.sequential is not None
    tail = 50.0 * verdict.sequential.look_alpha
    assert np.allclose(np.percentile(finite, [tail, 100.0 - tail]), verdict.ci, rtol=0, atol=1e-12)

    before = len(views.HISTOGRAM_CACHE)
    first = pages.get(f"/claims/{name}/bootstrap.svg")
    assert first.status_code == 200 and first.headers["content-type"] == "image/svg+xml"
    assert first.text.startswith("<svg")
    assert '<g id="bootstrap-interval">' in first.text
    assert first.text.count('<g id="bootstrap-histogram">') > 5
    assert "<dc:date>" not in first.text
    assert len(views.HISTOGRAM_CACHE) == before + 1
    again = pages.get(f"/claims/{name}/bootstrap.svg")
    assert again.content == first.content and len(views.HISTOGRAM_CACHE) == before + 1
    # the same verdict drawn again from scratch gives the same bytes
    views.HISTOGRAM_CACHE.clear()
    assert pages.get(f"/claims/{name}/bootstrap.svg").content == first.content


def test_the_experiment_page_shows_counts_units_in_pages_the_csv_and_its_claims(
    pages: TestClient,
) -> None:
    info = pages.get(f"/experiments/{PAIRWISE}", headers={"accept": "*/*"}).json()
    n_units = info["n_units"]
    assert n_units > 50  # two pages
    first = pages.get(f"/experiments/{PAIRWISE}").text
    units = first[first.index('id="units"') :]
    assert units.count("<tr>\n") - 1 == 50  # the header row, then one page
    assert f"of {n_units:,}" in first and f"{info['n_rows']:,}" in first
    assert f'href="/experiments/{PAIRWISE}/results?format=csv"' in first
    assert 'rel="next"' in first and 'rel="prev"' not in first
    claims = first[first.index('id="experiment-claims"') : first.index('id="units"')]
    on_it = [n for n, s in CLAIMS.items() if s["experiment"] == PAIRWISE]
    assert sorted(re.findall(r'<a href="/claims/([^"]+)">', claims)) == sorted(on_it)
    assert "name: " + PAIRWISE in first  # the spec

    last = pages.get(f"/experiments/{PAIRWISE}?page=2").text
    rows = last[last.index('id="units"') :].count("<tr>\n") - 1
    assert rows == n_units - 50 and 'rel="prev"' in last
    assert pages.get(f"/experiments/{PAIRWISE}?page=3").status_code == 422
    assert pages.get(f"/experiments/{PAIRWISE}?page=0").status_code == 422

    csv = pages.get(f"/experiments/{SAMEBODY}/results?format=csv")
    assert csv.status_code == 200 and csv.text.startswith("seed,")


def test_every_claim_with_an_interval_gets_its_histogram_whatever_the_interval(
    pages: TestClient, loaded: Loaded
) -> None:
    _, verdicts = loaded
    with_ci = {n: v for n, v in verdicts.items() if v["ci"] is not None}
    methods = {v["bootstrap"]["interval"] for v in with_ci.values()}
    assert len(methods) > 1  # e.g. percentile, t and a cluster t interval
    for name in with_ci:
        svg = pages.get(f"/claims/{name}/bootstrap.svg").text
        assert '<g id="bootstrap-interval">' in svg, name
        html = pages.get(f"/claims/{name}").text
        method = with_ci[name]["bootstrap"]["interval"]
        assert views.INTERVAL_WORDS[method].replace("'", "&#39;") in html, name
