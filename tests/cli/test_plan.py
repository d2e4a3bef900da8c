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
