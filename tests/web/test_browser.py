"""The dashboard in a real browser: headless Chromium (the system's, driven by Playwright)
on a real ``gate serve`` holding the synthetic producer's ``planted`` data and the
committed paper data, with their claims.

Every page must load with no console error and no request leaving loopback; the
screenshots go to ``$GATE_SCREENSHOT_DIR`` (default: a temporary folder), as test
artefacts. Without Chromium or Playwright the module skips, unless
``GATE_REQUIRE_BROWSER=1`` (``.ci/run`` sets it and installs Chromium).
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import httpx
import pytest
from sqlalchemy import update

from gate_service.cli.check import load_claims
from gate_service.cli.demo import CLAIMS_FILE, load_data
from gate_service.db import tokens
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.db.models import ApiTokenRow
from gate_service.db.store_util import utcnow
from gate_service.verdicts.units_needed import from_verdict
from producers.client import GateClient, ServiceRefused
from producers.runner import run_producer
from tests.utils.paths import REPO
from tests.utils.server import LiveServer, start_server

LOOPBACK = {"127.0.0.1", "localhost", "::1"}
#: its random-forest leave-one-out fits take ~15 s on two cores; tests/test_paper_claims.py
#: checks it, and the browser sees the same kind in distance-beats-target-prior
SLOW_CLAIMS = {"oracle-beats-class-bit", *(f"oracle-beats-class-bit-seed{k}" for k in range(1, 5))}


def _chromium() -> str | None:
    configured = os.environ.get("GATE_CHROMIUM")
    if configured:
        return configured
    return shutil.which("chromium") or shutil.which("chromium-browser")


def _require_browser() -> Any:
    required = os.environ.get("GATE_REQUIRE_BROWSER") == "1"
    executable = _chromium()
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        if required:
            pytest.fail("GATE_REQUIRE_BROWSER=1 but playwright is not installed")
        pytest.skip("playwright is not installed (pip install -e '.[test]')")
    if executable is None:
        if required:
            pytest.fail("GATE_REQUIRE_BROWSER=1 but no chromium on PATH (apt-get install chromium)")
        pytest.skip("no chromium on PATH (apt-get install chromium)")
    return sync_playwright, executable


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    sync_playwright, executable = _require_browser()
    with sync_playwright() as playwright:
        launched = playwright.chromium.launch(executable_path=executable)
        yield launched
        launched.close()


@pytest.fixture(scope="module")
def shots(tmp_path_factory: pytest.TempPathFactory) -> Path:
    configured = os.environ.get("GATE_SCREENSHOT_DIR")
    folder = Path(configured) if configured else tmp_path_factory.mktemp("screenshots")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def _migrated(folder: Path) -> str:
    url = f"sqlite:///{folder / 'gate.db'}"
    database = Database(url)
    upgrade(database.engine)
    database.dispose()
    return url


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[LiveServer, dict[str, Any]]]:
    """gate serve with the planted and the paper data and their claims; the dashboard JSON."""
    folder = tmp_path_factory.mktemp("browser")
    with start_server(_migrated(folder), folder / "server.log") as server:
        with GateClient(server.url) as client:
            run_producer("synthetic", "planted", client, workers=0, progress=False)
            load_data(client, REPO / "data")
            claims = [c for c in load_claims(CLAIMS_FILE) if c["name"] not in SLOW_CLAIMS]
            claims += load_claims(REPO / "claims" / "synthetic.yaml")
            for spec in claims:
                spec = {**spec, "n_boot": min(int(spec.get("n_boot", 10_000)), 2_000)}
                try:
                    client.post("/claims", f"claim {spec['name']}", spec)
                except ServiceRefused as refused:  # its page shows the reason (test below)
                    assert spec.get("expect") == "refused" and refused.status == 422, refused
        dashboard = httpx.get(f"{server.url}/verdicts", timeout=60).json()
        yield server, dashboard


@dataclass
class Watched:
    """A page, and what it did: console errors and the URL of every request."""

    page: Any
    errors: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)

    def check(self) -> None:
        assert self.errors == [], self.errors
        for url in self.requests:
            parts = urlsplit(url)
            assert parts.scheme == "data" or parts.hostname in LOOPBACK, url


@pytest.fixture
def watched(browser: Any) -> Iterator[Watched]:
    context = browser.new_context(viewport={"width": 1360, "height": 900})
    page = context.new_page()
    seen = Watched(page)
    page.on("console", lambda m: seen.errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: seen.errors.append(str(e)))
    page.on("request", lambda r: seen.requests.append(r.url))
    yield seen
    context.close()
    seen.check()


def _open(seen: Watched, url: str, status: int = 200) -> Any:
    response = seen.page.goto(url, wait_until="networkidle")
    assert response is not None and response.status == status, url
    return seen.page


def test_the_dashboard(
    served: tuple[LiveServer, dict[str, Any]], watched: Watched, shots: Path
) -> None:
    server, dashboard = served
    verdicts = {v["claim"]: v for v in dashboard["verdicts"]}
    page = _open(watched, server.url + "/")
    rows = page.locator("#claims tbody tr[data-claim]")
    assert rows.count() == len(verdicts) >= 9
    for i in range(rows.count()):
        name = rows.nth(i).get_attribute("data-claim")
        badge = rows.nth(i).locator(".badge")
        assert badge.get_attribute("data-verdict") == verdicts[name]["verdict"], name
        assert verdicts[name]["verdict"] in badge.inner_text()
    plotted = sorted(n for n, v in verdicts.items() if v["ci"] is not None)
    assert page.locator("#forest svg").count() == 1
    marks = page.locator("#forest svg g[id^='interval-']")
    assert sorted(m.get_attribute("id")[len("interval-"):] for m in marks.all()) == plotted
    assert page.locator("#forest svg").bounding_box()["height"] > 200
    # a panel per scale (correlations apart from differences), rows under their experiment
    panels = page.locator("#forest svg g[id^='panel-']")
    assert panels.count() >= 3
    boxes = [panels.nth(i).bounding_box() for i in range(panels.count())]
    assert all(a["y"] + a["height"] <= b["y"] + 1 for a, b in zip(boxes, boxes[1:], strict=False)), boxes
    forest_text = page.locator("#forest svg").text_content() or ""
    for experiment in {v["experiment"] for n, v in verdicts.items() if v["ci"] is not None}:
        assert experiment in forest_text, experiment
    refused = {a.inner_text() for a in page.locator("#refused a").all()}
    assert refused == {c["name"] for c in load_claims(CLAIMS_FILE) if c.get("expect") == "refused"}
    summary = dashboard["summary"]
    for key in ("pass", "fail", "inconclusive", "descriptive", "stale"):
        card = page.locator(f"[data-count='{key}'] .n")
        assert card.inner_text() == str(summary[key]), key
    page.screenshot(path=str(shots / "dashboard.png"), full_page=True)

    # filter with the form, then sort by a header link: plain GETs, no script
    page.select_option("select[name=verdict]", "pass")
    page.click("form.filters button[type=submit]")
    page.wait_for_load_state("networkidle")
    assert "verdict=pass" in page.url
    badges = page.locator("#claims tbody .badge")
    passing = [n for n, v in verdicts.items() if v["verdict"] == "pass"]
    assert badges.count() == len(passing) and {b.inner_text() for b in badges.all()} == {
        "\u25cf pass"
    }
    page.click("#claims thead a:has-text('estimate')")
    page.wait_for_load_state("networkidle")
    assert "sort=estimate" in page.url and "verdict=pass" in page.url
    shown = [r.get_attribute("data-claim") for r in page.locator("#claims tbody tr").all()]
    estimates = [verdicts[n]["estimate"] for n in shown]
    assert estimates == sorted(estimates, reverse=True)


def test_a_claim_page(
    served: tuple[LiveServer, dict[str, Any]], watched: Watched, shots: Path
) -> None:
    server, dashboard = served
    name = "distance-beats-target-prior"
    verdict = next(v for v in dashboard["verdicts"] if v["claim"] == name)
    page = _open(watched, f"{server.url}/claims/{name}")
    assert page.locator("h1 .badge").get_attribute("data-verdict") == verdict["verdict"]
    assert page.locator("#baselines tbody tr").count() == len(verdict["baselines"])
    assert "kind: beats_baseline" in page.locator("#spec").inner_text()
    assert verdict["power"]["note"] in page.locator("#power").inner_text()
    assert page.locator("#history tbody tr").count() == 1
    image = page.locator("#histogram img")
    assert image.evaluate("img => img.complete && img.naturalWidth > 0")
    svg = page.request.get(image.evaluate("img => img.src")).text()
    assert svg.count('<g id="bootstrap-interval">') == 1
    page.screenshot(path=str(shots / "claim.png"), full_page=True)

    # units needed, the sentence gate check --markdown gives
    spec = httpx.get(f"{server.url}/claims/{name}", timeout=30).json()["spec"]
    plan = from_verdict(verdict, spec)
    if plan is not None:
        assert page.locator("#units-needed").inner_text() == plan.text()
    # the Tests panel sits above the Spec panel, and nothing in it runs out of its box
    tests_box = page.locator("#tests-panel").bounding_box()
    spec_box = page.locator("#spec-panel").bounding_box()
    assert tests_box["y"] + tests_box["height"] <= spec_box["y"] + 1, (tests_box, spec_box)
    assert page.locator("#tests").evaluate("t => t.scrollWidth <= t.clientWidth + 1")
    assert page.locator("#tests-panel").evaluate(
        "s => [...s.querySelectorAll('td, span')].every(e => "
        "e.getBoundingClientRect().right <= s.getBoundingClientRect().right + 1)"
    )
    # the histogram: the interval's band never over the pass region's fill (olive), and
    # its end labels clear of the zero line, on a claim whose interval ends near 0
    near = min(
        (v for v in dashboard["verdicts"] if v["ci"] is not None and v["kind"] != "flatness"),
        key=lambda v: min(abs(v["ci"][0]), abs(v["ci"][1])),
    )
    _open(watched, f"{server.url}/claims/{near['claim']}")
    drawn = page.request.get(f"{server.url}/claims/{near['claim']}/bootstrap.svg").text()
    figure = page.context.new_page()
    figure.set_content(f"<html><body style='margin:0'>{drawn}</body></html>")
    box = {
        gid: figure.evaluate(
            "id => { const e = document.getElementById(id); if (!e) return null;"
            " const r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; }",
            gid,
        )
        for gid in ("bootstrap-interval", "pass-region", "zero-line", "ci-label-low",
                    "ci-label-high")
    }
    figure.screenshot(path=str(shots / "histogram-near-zero.png"))
    figure.close()
    assert box["pass-region"] is not None, near["claim"]  # it has a pass region to draw
    # (under a pixel: the band and the strip share the edge y = 0, up to rounding)
    assert _overlap(box["bootstrap-interval"], box["pass-region"]) < 1.0, box
    for label in ("ci-label-low", "ci-label-high"):
        assert _overlap(box[label], box["zero-line"], pad=0.5) < 1.0, (label, box)
    assert _overlap(box["ci-label-low"], box["ci-label-high"]) < 1.0, box
    page.screenshot(path=str(shots / "claim-near-zero.png"), full_page=True)


def _overlap(a: list[float], b: list[float], pad: float = 0.0) -> float:
    """The area two [left, top, right, bottom] boxes share (each widened by `pad`: a
    zero-width line still has an area)."""
    width = min(a[2], b[2] + pad) - max(a[0], b[0] - pad)
    height = min(a[3], b[3]) - max(a[1], b[1])
    return max(0.0, width) * max(0.0, height)


def test_a_refused_claims_page(
    served: tuple[LiveServer, dict[str, Any]], watched: Watched, shots: Path
) -> None:
    server, _ = served
    name = "diversity-without-volume-control-refused"
    page = _open(watched, f"{server.url}/claims/{name}")
    assert page.locator("h1 .badge").get_attribute("data-verdict") == "refused"
    assert "volume" in page.locator("#refusal-reason").inner_text()
    assert f"name: {name}" in page.locator("#spec").inner_text()
    page.screenshot(path=str(shots / "claim-refused.png"), full_page=True)


def test_an_experiment_page(
    served: tuple[LiveServer, dict[str, Any]], watched: Watched, shots: Path
) -> None:
    server, dashboard = served
    name = "embodiment.pairwise.v1"
    page = _open(watched, f"{server.url}/experiments/{name}")
    assert page.locator("#units tbody tr").count() == 50
    assert page.locator("#csv").get_attribute("href") == f"/experiments/{name}/results?format=csv"
    listed = {a.inner_text() for a in page.locator("#experiment-claims a").all()}
    assert listed == {v["claim"] for v in dashboard["verdicts"] if v["experiment"] == name}
    page.screenshot(path=str(shots / "experiment.png"), full_page=True)
    page.click("a[rel=next]")
    page.wait_for_load_state("networkidle")
    assert page.url.endswith("?page=2") and page.locator("#units tbody tr").count() == 50


def test_signing_in_keeps_the_token_out_of_every_url(
    served: tuple[LiveServer, dict[str, Any]], watched: Watched, shots: Path
) -> None:
    server, _ = served
    database = Database(server.database_url)
    with database.session() as session:
        token = tokens.create(session, "read", "browser")
    try:
        page = _open(watched, f"{server.url}/?verdict=pass", status=401)
        # Chromium reports the 401 of the page itself; that one is expected
        assert watched.errors == [
            "Failed to load resource: the server responded with a status of 401 (Unauthorized)"
        ]
        watched.errors.clear()
        page.screenshot(path=str(shots / "login.png"))
        page.fill("#token", token)
        page.click("form[action='/login'] button[type=submit]")
        page.wait_for_load_state("networkidle")
        assert page.url == f"{server.url}/?verdict=pass"
        assert page.locator("h1").inner_text() == "Verdicts"
        (cookie,) = page.context.cookies()
        assert cookie["name"] == "gate_token" and cookie["httpOnly"] is True
        assert cookie["sameSite"] == "Strict"
        assert page.evaluate("document.cookie") == ""  # no script can read it
        assert watched.requests and not [u for u in watched.requests if token in u]

        # a stale verdict: its command for everyone, and for an admin a button that runs it
        name, experiment = "synthetic-same-body", "synthetic.samebody.v1"
        with database.session() as session:
            admin = tokens.create(session, "admin", "browser-admin")
        bearer = {"authorization": f"Bearer {admin}"}
        rows = httpx.get(f"{server.url}/experiments/{experiment}/results",
                         params={"limit": 1}, headers=bearer, timeout=30).json()["rows"]
        posted = httpx.post(f"{server.url}/experiments/{experiment}/results", headers=bearer,
                            json={"rows": [{**rows[0], "unit": {"seed": "99"}}]}, timeout=60)
        assert posted.json()["inserted"] == 1, posted.text
        page = _open(watched, f"{server.url}/claims/{name}")  # the read token's cookie
        assert page.locator("#stale").is_visible()
        command = page.locator("#reevaluate-command").inner_text()
        assert command == (f'curl -X POST -H "Authorization: Bearer $GATE_TOKEN" '
                           f"{server.url}/claims/{name}/evaluate")
        assert page.locator("#reevaluate").count() == 0
        page.screenshot(path=str(shots / "claim-stale.png"), full_page=True)
        _open(watched, f"{server.url}/login?next=/claims/{name}")
        page.fill("#token", admin)
        page.click("form[action='/login'] button[type=submit]")
        page.wait_for_load_state("networkidle")
        assert page.url == f"{server.url}/claims/{name}"
        assert page.locator("#reevaluate button").is_visible()
        page.screenshot(path=str(shots / "claim-stale-admin.png"), full_page=True)
        page.click("#reevaluate button")
        page.wait_for_load_state("networkidle")
        assert page.url == f"{server.url}/claims/{name}"
        assert page.locator("#stale").count() == 0 and page.locator("h1 .flag.stale").count() == 0
        history = httpx.get(f"{server.url}/claims/{name}/verdicts", headers=bearer,
                            timeout=30).json()
        assert [v["stale"] for v in history[:2]] == [False, True]
        assert not [u for u in watched.requests if admin in u]
    finally:  # back to open mode for any test after this one
        with database.session() as session:
            session.execute(update(ApiTokenRow).values(revoked_at=utcnow()))
            session.commit()
        database.dispose()
