"""``gate plan``: units needed before any data exist, one line per claim."""

from __future__ import annotations

from pathlib import Path

import pytest

from gate_service.cli import main
from gate_service.cli.check_report import Outcome, markdown

CLAIMS = """claims:
  - {name: law, kind: association, experiment: e.v1, outcome: y, x: {covariate: d},
     metric: pearson, bootstrap: {scheme: iid, keys: []}}
  - {name: new-beats-old, kind: contrast, experiment: e.v1, measures: [p, q],
     direction: greater, bootstrap: {scheme: iid, keys: []}}
  - {name: pairs, kind: association, experiment: e.v1, outcome: y, x: {covariate: d},
     bootstrap: {scheme: crossed, keys: [s, t]}}
"""


def test_plan_before_data(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "claims.yaml"
    path.write_text(CLAIMS)
    assert main(["plan", str(path), "--effect", "0.5", "--sd", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == [
        "law: 80% power at an effect of 0.5 needs 30 independent units [fisher_z]",
        "new-beats-old: 80% power at an effect of 0.5 needs 34 independent units [paired_t]",
        "pairs: no plan: bootstrap.scheme: a crossed design's units needed depend on how its "
        "keys' variance splits, which only data show; post a pilot and run gate plan --url "
        "URL to scale from its verdict",
    ]
    assert main(["plan", str(path), "--effect", "-1"]) == 2
    assert capsys.readouterr().err == "gate: error: --effect: must be positive, got -1.0\n"


def test_the_markdown_table_says_units_needed() -> None:
    claim = {"name": "law", "kind": "association", "direction": "positive"}
    verdict = {
        "claim": "law",
        "kind": "association",
        "verdict": "fail",
        "reason": "the interval includes 0",
        "estimate": 0.2,
        "ci": [-0.1, 0.5],
        "n_units": 20,
        "metric": {"name": "pearson", "value": 0.2},
        "bootstrap": {"scheme": "iid", "keys": []},
        "power": {"mde": 0.58, "standard_error": 0.2},
    }
    text = markdown([Outcome(claim, verdict, True)], source="claims.yaml")
    assert (
        "Units needed: 80% power at an effect of 0.2 needs 194 independent units (now 20) "
        "[fisher_z]." in text
    )


def test_the_markdown_says_units_needed_by_simulation_for_a_crossed_design() -> None:
    claim = {"name": "pairs", "kind": "association", "direction": "positive"}
    verdict = {
        "claim": "pairs",
        "kind": "association",
        "verdict": "fail",
        "reason": "the interval includes 0",
        "estimate": 0.1,
        "ci": [-0.1, 0.3],
        "n_units": 400,
        "n_clusters": 20,
        "metric": {"name": "pearson", "value": 0.1},
        "bootstrap": {"scheme": "crossed", "keys": ["s", "t"]},
        "power": {"mde": 0.3, "standard_error": 0.1},
        # se 0.1 at 20 levels falling as 1 / levels: 0.1 / 2.8016 = 0.0357 at 56 levels
        "tests": {
            "design_simulation": {
                "kind": "crossed",
                "pilot_levels": [20, 20],
                "levels": [20, 40, 80],
                "standard_errors": [0.1, 0.05, 0.025],
                "bootstrap_errors": [0.1, 0.05, 0.025],
                "draws": 400,
            }
        },
    }
    text = markdown([Outcome(claim, verdict, True)], source="claims.yaml")
    assert (
        "Units needed: 80% power at an effect of 0.1 needs 57 levels of each of s, t (now 20) "
        "[simulation]." in text
    ), text


def test_the_markdown_links_each_claim_to_its_page() -> None:
    claim = {"name": "law", "kind": "association"}
    verdict = {"claim": "law", "kind": "association", "verdict": "pass", "reason": "r"}
    text = markdown(
        [Outcome(claim, verdict, True)], source="c.yaml", base_url="https://gate.example/"
    )
    assert "| [law](https://gate.example/claims/law) |" in text
    plain = markdown([Outcome(claim, verdict, True)], source="c.yaml")
    assert "| law |" in plain and "](" not in plain


def test_a_base_url_that_is_not_a_url_is_refused_before_any_claim(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "claims.yaml"
    path.write_text(CLAIMS)
    status = main(
        ["check", str(path), "--url", "http://127.0.0.1:9", "--base-url", "gate.example"]
    )
    assert status == 2
    assert capsys.readouterr().err == (
        "gate: error: --base-url: expected an http:// or https:// URL, got 'gate.example'\n"
    )
