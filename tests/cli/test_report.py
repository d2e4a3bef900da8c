"""``gate report``: the committed reproduction report regenerates byte for byte from data/,
and the descriptive computations, verdict fields and agree rules on hand-computed cases."""

from __future__ import annotations

import csv
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from gate_service.cli.demo import load_data
from gate_service.cli.errors import CommandError
from gate_service.cli.report import VALUES_FILE, Evidence, Ours, build_report, load_values
from gate_service.cli.report.agree import (
    AGREE,
    DIFFERS,
    NO_VERDICT,
    NOT_RUN,
    agreement,
    rule_text,
    trivial,
)
from gate_service.cli.report.sources import (
    curve_spearmans,
    level_differences,
    ours_for,
    select,
)
from gate_service.cli.report.values import Entry, Paper, Section
from producers.client import GateClient
from tests.utils.paths import REPO
from tests.utils.server import LiveServer

COMMITTED = REPO / "docs" / "reproduction.md"


def unit(measure: float, **keys: Any) -> dict[str, Any]:
    """A unit-table row: string unit keys, typed covariates, one measure ``y``."""
    covariates = {k: v for k, v in keys.items() if not isinstance(v, str) or k == "cls"}
    return {
        "unit": {k: v for k, v in keys.items() if k not in covariates},
        "measures": {"y": measure},
        "covariates": covariates,
    }


def entry(ours: dict[str, Any], paper: Paper | None = None, **agree: Any) -> Entry:
    return Entry("ref", "label", paper or Paper(), ours, agree, "known cause", 3)


def evidence(
    units: list[dict[str, Any]] | None = None,
    answers: dict[str, dict[str, Any]] | None = None,
    rows: list[dict[str, Any]] | None = None,
) -> Evidence:
    answers = answers or {}
    return Evidence(
        claims={name: {"name": name, "experiment": "e"} for name in answers},
        answers=answers,
        units={"e": units or []},
        rows={"e": rows or []},
    )


# ---- descriptive computations -------------------------------------------------------------


GRID = [
    unit(0.5, target="a", k="6", cls="arm"),
    unit(0.3, target="a", k="1", cls="arm"),
    unit(0.2, target="b", k="6", cls="leg"),
    unit(0.4, target="b", k="1", cls="leg"),
    unit(0.6, target="b", k="1", cls="leg"),
    unit(0.9, target="c", k="3", cls="leg"),  # no k = 1 or 6: left out of a difference
]


def test_select_matches_keys_and_covariates_as_text_and_lists_as_any_of() -> None:
    assert len(select(GRID, {"k": 6})) == 2  # the unit key "6" matches the number 6
    assert len(select(GRID, {"cls": ["arm", "leg"], "k": [1, 3]})) == 4
    flagged = [unit(0.1, same_body=True), unit(0.2, same_body=False)]
    assert [u["measures"]["y"] for u in select(flagged, {"same_body": True})] == [0.1]
    assert select(GRID, {"missing": 1}) == []


def test_level_differences_average_within_a_level_then_difference_per_group() -> None:
    # a: 0.5 - 0.3 = 0.2; b: 0.2 - mean(0.4, 0.6) = -0.3; c lacks both levels
    diffs = level_differences(GRID, "y", "k", [6, 1], ["target"])
    assert diffs == pytest.approx([0.2, -0.3])


def test_curve_spearmans_per_group_and_zero_for_a_constant_curve() -> None:
    units = [
        unit(y, target=t, k=str(k))
        for t, ys in (("a", (0.1, 0.2, 0.3)), ("b", (0.3, 0.2, 0.25)), ("c", (0.4, 0.4, 0.4)))
        for k, y in zip((1, 3, 6), ys, strict=True)
    ]
    # b: ranks of y (3, 1, 2) against (1, 2, 3): rho = 1 - 6 * (4 + 1 + 1) / (3 * 8) = -0.5
    assert curve_spearmans(units, "y", "k", ["target"]) == pytest.approx([1.0, -0.5, 0.0])


@pytest.mark.parametrize(
    ("compute", "extra", "value", "n"),
    [
        ("mean", {}, (0.5 + 0.3 + 0.2 + 0.4 + 0.6 + 0.9) / 6, 6),
        ("median", {}, 0.45, 6),
        # sample sd of (0.5, 0.3) is 0.1414...; se = sd / sqrt(2) = 0.1
        ("se", {"where": {"target": "a"}}, 0.1, 2),
        ("fraction_above", {"threshold": 0.45}, 3 / 6, 6),
        ("count_above", {"threshold": 0.45}, 3.0, 6),
        ("level_difference", {"factor": "k", "levels": [6, 1], "by": ["target"]}, -0.05, 2),
        (
            "level_difference",
            {"factor": "k", "levels": [6, 1], "by": ["target"], "statistic": "positive"},
            1.0,
            2,
        ),
    ],
)
def test_computations_on_a_unit_table(
    compute: str, extra: dict[str, Any], value: float, n: int
) -> None:
    ours = ours_for(
        entry({"compute": compute, "experiment": "e", "measure": "y", **extra}), evidence(GRID)
    )
    assert ours.value == pytest.approx(value)
    assert ours.n_units == n and ours.missing is None


def test_replicate_difference_reads_rows_per_seed() -> None:
    rows = []
    for seed, (same, crosses) in enumerate([(0.3, (0.1, 0.2)), (0.1, (0.2, 0.2))]):
        rows.append({**unit(same, same_body=True), "replicate": seed})
        rows += [{**unit(c, same_body=False), "replicate": seed} for c in crosses]
    spec = {
        "compute": "replicate_difference",
        "experiment": "e",
        "measure": "y",
        "factor": "same_body",
        "levels": [True, False],
    }
    # seed 0: 0.3 - 0.15 = +0.15; seed 1: 0.1 - 0.2 = -0.1
    assert ours_for(entry(spec), evidence(GRID, rows=rows)).value == pytest.approx(0.025)
    counted = ours_for(entry({**spec, "statistic": "positive"}), evidence(GRID, rows=rows))
    assert (counted.value, counted.text) == (1.0, "1 of 2 positive")


def test_a_computation_with_rows_reads_the_stored_rows_of_one_replicate() -> None:
    rows = [{**unit(y, target=t), "replicate": seed} for seed, t, y in (
        (0, "a", 0.2), (0, "b", 0.0), (1, "a", 0.4), (1, "b", 0.1), (2, "a", 0.9)
    )]
    spec = {"compute": "mean", "experiment": "e", "measure": "y", "rows": True}
    at_seed_1 = ours_for(entry({**spec, "where": {"replicate": 1}}), evidence(GRID, rows=rows))
    assert (at_seed_1.value, at_seed_1.n_units) == (pytest.approx(0.25), 2)
    everywhere = ours_for(entry(spec), evidence(GRID, rows=rows))
    assert (everywhere.value, everywhere.n_units) == (pytest.approx(0.32), 5)
    # without rows: the unit table (GRID's six units), where no unit has a replicate
    units_only = ours_for(entry({k: v for k, v in spec.items() if k != "rows"}), evidence(GRID))
    assert units_only.n_units == 6


def test_no_data_or_no_claim_is_not_run_with_the_reason() -> None:
    none = ours_for(entry({"compute": "mean", "experiment": "e", "measure": "y"}), evidence([]))
    assert (none.ran, none.missing) == (False, "no rows of e in the data")
    claim = ours_for(entry({"claim": "absent", "field": "estimate"}), evidence(GRID))
    assert (claim.ran, claim.missing) == (False, "claim absent is not in the claim file")
    static = ours_for(entry({"not_run": "issue 14"}), evidence(GRID))
    assert (static.ran, static.missing) == (False, "issue 14")


# ---- values from verdicts ----------------------------------------------------------------


VERDICT: dict[str, Any] = {
    "verdict": "fail",
    "reason": "r",
    "estimate": -0.1,
    "ci": [-0.3, 0.1],
    "n_units": 42,
    "metric": {"name": "spearman", "value": 0.2},
    "power": {"mde": 0.672, "note": "minimum detectable correlation"},
    "baselines": [{"name": "target_prior", "value": 0.3, "gap": -0.1, "gap_ci": [-0.4, 0.2]}],
    "tests": {
        "t": {"statistic": 2.5, "p": 0.03},
        "per": [{"ratio": 0.5}, {"ratio": 2.0}, {"ratio": 1.6}, {"ratio": None}],
    },
}


@pytest.mark.parametrize(
    ("spec", "value", "ci", "n"),
    [
        ({"field": "estimate"}, -0.1, (-0.3, 0.1), 42),
        ({"field": "metric"}, 0.2, None, 42),
        ({"field": "power"}, 0.672, None, 42),
        ({"field": "baseline", "name": "target_prior"}, 0.3, None, 42),
        ({"field": "gap", "name": "target_prior"}, -0.1, (-0.4, 0.2), 42),
        ({"field": "test", "path": ["t", "statistic"]}, 2.5, None, 42),
        ({"field": "list", "path": ["per"], "key": "ratio", "statistic": "median"}, 1.6, None, 3),
        ({"field": "list", "path": ["per"], "key": "ratio", "threshold": 1.5}, 2.0, None, 3),
        ({"field": "mean_of", "path": ["per"], "key": "ratio"}, 4.1 / 3, None, 3),
    ],
)
def test_verdict_fields(spec: dict[str, Any], value: float, ci: Any, n: int) -> None:
    ours = ours_for(entry({"claim": "c", **spec}), evidence(GRID, {"c": VERDICT}))
    assert ours.value == pytest.approx(value)
    assert ours.ci == ci and ours.n_units == n and ours.verdict == "fail"


def test_several_claims_and_a_refusal() -> None:
    wide: dict[str, Any] = {**VERDICT, "ci": [-0.5, 0.5]}
    answers: dict[str, dict[str, Any]] = {
        "a": wide,
        "b": VERDICT,
        "r": {"refused": "needs a unit_exception"},
    }
    ratio = ours_for(
        entry({"claims": ["a", "b"], "field": "ci_width_ratio"}), evidence(GRID, answers)
    )
    assert ratio.value == pytest.approx(1.0 / 0.4)
    spans = ours_for(
        entry({"claims": ["a", "b"], "field": "max_abs_estimate"}), evidence(GRID, answers)
    )
    assert (spans.value, spans.text) == (0.1, "2 of 2 intervals contain 0")
    refused = ours_for(entry({"claim": "r", "field": "verdict"}), evidence(GRID, answers))
    assert (refused.verdict, refused.text, refused.missing) == (
        "refused",
        "needs a unit_exception",
        None,
    )
    no_value = ours_for(entry({"claim": "r", "field": "estimate"}), evidence(GRID, answers))
    assert no_value.value is None and no_value.missing == "refused"
    inconclusive = {"verdict": "inconclusive", "reason": "4 levels", "estimate": None}
    gone = ours_for(entry({"claim": "i", "field": "estimate"}), evidence(GRID, {"i": inconclusive}))
    assert gone.ran and gone.missing == "inconclusive: 4 levels"


# ---- the agree rule ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("rule", "paper", "ours", "outcome"),
    [
        ({"value": "in_interval"}, Paper(value=0.05), Ours(value=0.0, ci=(-0.1, 0.1)), AGREE),
        ({"value": "in_interval"}, Paper(value=0.15), Ours(value=0.0, ci=(-0.1, 0.1)), DIFFERS),
        ({"value": "within", "tolerance": 0.05}, Paper(value=0.30), Ours(value=0.26), AGREE),
        ({"value": "within", "tolerance": 0.05}, Paper(value=0.30), Ours(value=0.24), DIFFERS),
        ({"value": "within", "rel_tolerance": 0.25}, Paper(value=400.0), Ours(value=490.0), AGREE),
        (
            {"value": "within", "rel_tolerance": 0.25},
            Paper(value=400.0),
            Ours(value=510.0),
            DIFFERS,
        ),
        (
            {"value": "in_interval_or_within", "tolerance": 0.05},
            Paper(value=0.3),
            Ours(value=0.0, ci=(-0.1, 0.1)),
            DIFFERS,
        ),
        (
            {"value": "in_interval_or_within", "tolerance": 0.05},
            Paper(value=0.3),
            Ours(value=0.26, ci=(0.2, 0.29)),
            AGREE,
        ),
        ({"value": "equal"}, Paper(value=4.0), Ours(value=4.0), AGREE),
        ({"value": "equal"}, Paper(value=4.0), Ours(value=3.0), DIFFERS),
        ({"value": "same_side", "threshold": 0.05}, Paper(value=0.0006), Ours(value=0.01), AGREE),
        ({"value": "same_side", "threshold": 0.05}, Paper(value=0.0006), Ours(value=0.2), DIFFERS),
        ({"verdict": "same"}, Paper(verdict="fail"), Ours(verdict="fail"), AGREE),
        ({"verdict": "same"}, Paper(verdict="refused"), Ours(verdict="fail"), DIFFERS),
        ({"n": "equal"}, Paper(n=42), Ours(value=1.0, n_units=42), AGREE),
        ({"n": "equal"}, Paper(n=42), Ours(value=1.0, n_units=126), DIFFERS),
        ({"interval": "zero_same"}, Paper(ci=(-0.7, 0.02)), Ours(value=0.0, ci=(-0.6, 0.3)), AGREE),
        (
            {"interval": "zero_same"},
            Paper(ci=(-0.7, -0.1)),
            Ours(value=0.0, ci=(-0.6, 0.3)),
            DIFFERS,
        ),
        ({"ours_above": 1.0}, Paper(), Ours(value=1.9), AGREE),
        ({"ours_above": 1.0}, Paper(), Ours(value=0.9), DIFFERS),
        ({"ours_below": 0.0}, Paper(), Ours(value=0.01), DIFFERS),
        (
            {"value": "within", "tolerance": 0.05},
            Paper(value=0.3),
            Ours(missing="refused"),
            DIFFERS,
        ),
        ({"verdict": "same"}, Paper(verdict="fail"), Ours(missing="issue 14", ran=False), NOT_RUN),
    ],
)
def test_agreement(rule: dict[str, Any], paper: Paper, ours: Ours, outcome: str) -> None:
    assert agreement(rule, paper, ours)[0] == outcome


def test_agreement_needs_every_condition_and_says_which_failed() -> None:
    rule = {"verdict": "same", "value": "in_interval", "n": "equal"}
    outcome, failed = agreement(
        rule,
        Paper(value=0.5, n=42, verdict="fail"),
        Ours(value=0.0, ci=(-0.1, 0.1), n_units=42, verdict="fail"),
    )
    assert (outcome, failed) == (DIFFERS, "the paper's value is outside our interval")
    assert rule_text(rule) == "same verdict, paper in our CI, same n"


# ---- the shipped entries on a table of the agreed diversity contract --------------------


CLASSES = {
    "ur5e": "arm",
    "ur10e": "arm",
    "panda": "arm",
    "go2": "quadruped",
    "anymal_c": "quadruped",
    "spot": "quadruped",
    "g1": "humanoid",
}


def diversity_units() -> list[dict[str, Any]]:
    """The collapsed units of embodiment.diversity.v1 as plan11.md agrees them."""
    units = []
    for i, (target, cls) in enumerate(CLASSES.items()):
        cells = [("controlled", t, k, t // k) for t in (30, 60, 120) for k in (1, 3, 6)]
        cells += [("uncontrolled", 20 * k, k, 20) for k in (1, 3, 6)]
        for design, t, k, per_source in cells:
            units.append(
                {
                    "unit": {
                        "target": target,
                        "design": design,
                        "k": str(k),
                        "episodes_per_source": str(per_source),
                    },
                    "measures": {"success_fewshot": 0.1 * i + 0.01 * k + 0.001 * t},
                    "covariates": {"target_class": cls, "t": float(t)},
                }
            )
    return units


def test_every_diversity_computation_of_the_shipped_file_finds_its_units() -> None:
    ev = Evidence({}, {}, {"embodiment.diversity.v1": diversity_units()}, {})
    computed = [
        e
        for s in load_values(VALUES_FILE)
        for e in s.entries
        if e.ours.get("experiment") == "embodiment.diversity.v1"
    ]
    assert len(computed) >= 20
    for e in computed:
        ours = ours_for(e, ev)
        assert ours.value is not None and ours.missing is None, (e.label, ours)
    by_label = {f"{e.ref}: {e.label}": ours_for(e, ev) for e in computed}
    # a Table 3 cell averages the seven bodies; y = 0.1 i + 0.01 k + 0.001 t
    cell = by_label["Table 3 T = 30: k = 3, mean few-shot success"]
    assert cell.n_units == 7 and cell.value == pytest.approx(0.3 + 0.03 + 0.03)
    # every (k = 6) - (k = 1) difference is 0.05 here, per body, per class, over T
    arms = by_label[
        "4.4 para 3: arms, budget-matched breadth minus depth, mean over the arms and T = 30, 60, 120"
    ]
    assert arms.n_units == 9 and arms.value == pytest.approx(0.05)
    uncontrolled = by_label[
        "4.4 para 3: uncontrolled curve, k = 6 - k = 1, mean over the seven held-out bodies"
    ]
    # uncontrolled totals grow with k too: 0.05 + 0.001 * (120 - 20)
    assert uncontrolled.n_units == 7 and uncontrolled.value == pytest.approx(0.15)
    rho = by_label[
        next(label for label in by_label if label.startswith("4.4 para 2: mean Spearman of k"))
    ]
    assert rho.value == pytest.approx(1.0)


# ---- the values file and the Markdown ----------------------------------------------------


def test_the_shipped_values_file_loads_and_names_each_table_and_section() -> None:
    sections = load_values(VALUES_FILE)
    titles = " ".join(s.title for s in sections)
    for part in ("Table 2.", "Table 3.", "Table 4.", *(f"Section 4.{i}." for i in range(1, 8))):
        assert part in titles
    table4 = next(s for s in sections if s.title.startswith("Table 4."))
    assert [e.ref for e in table4.entries] == [f"Table 4 row {i}" for i in range(1, 7)]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "sections: [{title: T, entries: [{ref: r, label: l, paper: {}, ours: {claim: c}, agree: {close: 1}}]}]",
            "agree: unknown rules ['close']",
        ),
        (
            "sections: [{title: T, entries: [{ref: r, label: l, paper: {}, ours: {compute: mode}, agree: {}}]}]",
            "unknown computation 'mode'",
        ),
        (
            "sections: [{title: T, entries: [{ref: r, label: l, paper: {}, ours: {}, agree: {}}]}]",
            "ours needs claim, claims, compute or not_run",
        ),
        (
            "sections: [{title: T, entries: [{label: l}]}]",
            "missing ['agree', 'ours', 'paper', 'ref']",
        ),
    ],
)
def test_a_malformed_values_file_is_one_line(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "values.yaml"
    path.write_text(text)
    with pytest.raises(CommandError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_values(path)


def test_markdown_is_deterministic_and_says_why_an_entry_differs() -> None:
    sections = (
        Section(
            "Table 9. A table",
            "a note",
            (
                Entry(
                    "T9 row 1",
                    "a gap",
                    Paper(value=-0.383, ci=(-0.698, -0.123), n=42, verdict="fail"),
                    {"claim": "c", "field": "estimate"},
                    {"verdict": "same", "value": "in_interval"},
                    "our bodies differ",
                    3,
                ),
                Entry(
                    "T9 row 2", "later", Paper(value=0.354), {"not_run": "issue 14"}, {}, None, 3
                ),
            ),
        ),
    )
    claims = {"c": {"name": "c", "experiment": "e", "expect": "fail"}}
    ev = Evidence(claims, {"c": VERDICT}, {"e": GRID}, {})
    text = build_report(sections, ev, source="test")
    assert text == build_report(sections, ev, source="test")
    assert (
        "| T9 row 1: a gap | -0.383, [-0.698, -0.123], n = 42, fail | -0.100, [-0.300, 0.100], "
        "n = 42 | fail | differs (rule: same verdict, paper in our CI) | the paper's value is outside "
        "our interval; the paper's interval excludes 0, ours does not; our bodies differ |"
    ) in text
    assert "| T9 row 2: later | 0.354 | — | — | not run | issue 14 |" in text
    assert (
        "**0 agree (0 of them trivially), 1 differ, 0 no verdict (control not passed), "
        "1 not run.**"
    ) in text
    assert "- T9 row 1, a gap: paper -0.383, [-0.698, -0.123], n = 42, fail; ours -0.100, " in text
    assert "| c | e | fail | fail | -0.100 [-0.300, 0.100] | 42 | r |" in text


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--data", "data", "--url", "http://127.0.0.1:1"], "--url and --data exclude each other"),
        (["--data", "{tmp}/none"], "--data {tmp}/none: no such directory"),
        (
            ["--data", "data", "--out", "{tmp}/no/r.md"],
            "--out {tmp}/no/r.md: no such directory {tmp}/no",
        ),
        ([], "no service URL: pass --url or set GATE_URL"),
        (["--values", "{tmp}/none.yaml"], "{tmp}/none.yaml"),
    ],
)
def test_a_user_mistake_is_one_line(tmp_path: Path, args: list[str], message: str) -> None:
    env = {k: v for k, v in os.environ.items() if k != "GATE_URL"}
    out = ["--out", str(tmp_path / "r.md")] if "--out" not in args else []
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "gate_service.cli",
            "report",
            *out,
            *(a.replace("{tmp}", str(tmp_path)) for a in args),
        ],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=env,
        timeout=120,
    )
    assert done.returncode == 2, done.stderr
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith("gate: error: ") and message.replace("{tmp}", str(tmp_path)) in line
    assert not (tmp_path / "r.md").exists()


# ---- the committed report ----------------------------------------------------------------


# slow: it posts all 26 claims of paper.yaml at 10,000 draws, on both cores (the claim
# pool's two workers): 24 s on an idle 2-core machine (load 1.8), 69 s beside other work
@pytest.mark.slow
@pytest.mark.usefixtures("menagerie_root")
def test_committed_report_regenerates_from_the_committed_data(tmp_path: Path) -> None:
    out = tmp_path / "reproduction.md"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "gate_service.cli",
            "report",
            "--data",
            str(REPO / "data"),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert out.read_text(encoding="utf-8") == COMMITTED.read_text(encoding="utf-8"), (
        "docs/reproduction.md differs from what the committed data give: run "
        "`gate report --data data/` and commit docs/reproduction.md"
    )


# ---- against a running service (--url) ----------------------------------------------------


@pytest.fixture
def db_url(sqlite_url: str) -> str:
    return sqlite_url


def test_report_from_a_running_service(live_server: LiveServer, tmp_path: Path) -> None:
    """--url: claims posted to the service, unit tables read from it; an experiment the
    service does not know is not run, a refused claim is shown refused with its reason."""
    with GateClient(live_server.url) as client:
        load_data(client, REPO / "data")
    law = {
        "name": "law",
        "kind": "association",
        "experiment": "embodiment.pairwise.v1",
        "outcome": "transfer_gain",
        "x": {"covariate": "distance"},
        "metric": "spearman",
        "direction": "negative",
        "bootstrap": {"scheme": "shared", "keys": ["source", "target"]},
        "n_boot": 500,
        "seed": 0,
        "expect": "fail",
    }
    refused = {**law, "name": "seeds", "unit": ["source", "target", "seed"], "expect": "refused"}
    claims = tmp_path / "claims.yaml"
    claims.write_text(yaml.safe_dump({"claims": [law, refused]}))
    values = tmp_path / "values.yaml"
    values.write_text(
        yaml.safe_dump(
            {
                "sections": [
                    {
                        "title": "Section 9. Test",
                        "entries": [
                            {
                                "ref": "9",
                                "label": "law",
                                # the sign of ours (-0.029): an opposite sign never agrees
                                "paper": {"value": -0.039, "verdict": "fail"},
                                "ours": {"claim": "law", "field": "estimate"},
                                "agree": {"verdict": "same"},
                            },
                            {
                                "ref": "9",
                                "label": "arms' gain",
                                "paper": {"value": 0.39},
                                "ours": {
                                    "compute": "mean",
                                    "experiment": "embodiment.loo.v1",
                                    "measure": "transfer_gain",
                                    "where": {"target_class": "arm"},
                                },
                                "agree": {"value": "within", "tolerance": 0.05},
                            },
                            {
                                "ref": "9",
                                "label": "unknown",
                                "paper": {"value": 1.0},
                                "ours": {
                                    "compute": "mean",
                                    "experiment": "nowhere.v1",
                                    "measure": "y",
                                },
                                "agree": {},
                            },
                        ],
                    }
                ]
            }
        )
    )
    out = tmp_path / "report.md"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "gate_service.cli",
            "report",
            "--url",
            live_server.url,
            "--claims",
            str(claims),
            "--values",
            str(values),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    text = out.read_text(encoding="utf-8")
    # the arms' mean seed-mean transfer gain, straight from the CSV
    gains: dict[str, list[float]] = {}
    with (REPO / "data" / "embodiment.loo.v1.csv").open() as f:
        for row in csv.DictReader(f):
            if row["target_class"] == "arm":
                gains.setdefault(row["target"], []).append(float(row["transfer_gain"]))
    arms = sum(sum(g) / len(g) for g in gains.values()) / len(gains)
    assert f"| 9: arms' gain | 0.39 | {arms:.3f}, n = 14 | — |" in text
    assert re.search(
        r"\| 9: law \| -0\.039, fail \| -0\.\d{3}, \[-?0\.\d{3}, -?0\.\d{3}\], "
        r"n = 812 \| fail \| agree \(rule: same verdict\) \|",
        text,
    )
    assert "| 9: unknown | 1 | — | — | not run | no rows of nowhere.v1 in the data |" in text
    assert "| seeds | embodiment.pairwise.v1 | refused | refused | — | — | unit_exception:" in text


# ---- the report's own rules (issue 26): one verdict, signs, the null, the control -------


def _controlled(met: bool, evaluated: str = "fail") -> dict[str, Any]:
    """The Ours fields of a verdict whose positive control passed (`met`) or has not."""
    return {
        "verdict": evaluated if met else "inconclusive",
        "evaluated_verdict": evaluated,
        "control_met": met,
        "control_text": None if met else "the positive control c has not passed (fail)",
    }


@pytest.mark.parametrize(
    ("rule", "paper", "ours", "outcome"),
    [
        # the paper gives a verdict: ours must be it, whatever the entry's rule says
        ({"n": "equal"}, Paper(n=12, verdict="fail"), Ours(value=0.1, n_units=12,
                                                            verdict="pass"), DIFFERS),
        # opposite signs never agree, even inside the interval
        ({"value": "in_interval"}, Paper(value=0.354),
         Ours(value=-0.36, ci=(-0.77, 0.4)), DIFFERS),
        ({"value": "in_interval"}, Paper(value=0.354, sign_unknown=True),
         Ours(value=-0.36, ci=(-0.77, 0.4)), AGREE),
        ({"value": "within", "tolerance": 0.05}, Paper(value=0.0), Ours(value=-0.01), AGREE),
        # the paper's interval excludes 0: ours must exclude it too, on the same side
        ({"verdict": "same"}, Paper(ci=(-0.7, -0.12), verdict="fail"),
         Ours(value=-0.06, ci=(-0.42, 0.23), verdict="fail"), DIFFERS),
        ({"verdict": "same"}, Paper(ci=(-0.7, -0.12), verdict="fail"),
         Ours(value=-0.3, ci=(-0.5, -0.1), verdict="fail"), AGREE),
        ({"verdict": "same"}, Paper(ci=(-0.7, -0.12), verdict="fail"),
         Ours(verdict="fail"), DIFFERS),
        # an agreement on fail needs the claim's control to have passed
        ({"verdict": "same"}, Paper(verdict="fail"), Ours(**_controlled(True)), AGREE),
        ({"verdict": "same"}, Paper(verdict="fail"), Ours(**_controlled(False)), NO_VERDICT),
        # ... and a difference stays a difference
        ({"verdict": "same", "n": "equal"}, Paper(n=42, verdict="fail"),
         Ours(n_units=126, **_controlled(False)), DIFFERS),
        # a pass is not held back by the control
        ({"verdict": "same"}, Paper(verdict="pass"),
         Ours(verdict="pass", evaluated_verdict="pass", control_met=False), AGREE),
    ],
)
def test_the_report_rules(rule: dict[str, Any], paper: Paper, ours: Ours, outcome: str) -> None:
    assert agreement(rule, paper, ours)[0] == outcome


def test_a_fail_without_its_control_says_so() -> None:
    outcome, why = agreement({"verdict": "same"}, Paper(verdict="fail"), Ours(**_controlled(False)))
    assert outcome == NO_VERDICT == "no verdict: control not passed"
    assert why == "the positive control c has not passed (fail)"


@pytest.mark.parametrize(
    ("rule", "paper", "ours", "stated", "label"),
    [
        ({"value": "within", "tolerance": 0.1}, Paper(value=0.039), Ours(value=-0.0), None,
         "both near 0"),
        ({"value": "within", "tolerance": 0.1}, Paper(value=0.3), Ours(value=0.33), None, None),
        ({"verdict": "same"}, Paper(ci=(-0.3, 0.1), verdict="fail"),
         Ours(value=0.2, ci=(-0.1, 0.4)), None, "both intervals contain 0"),
        ({"value": "equal"}, Paper(value=783), Ours(value=783), "by design", "by design"),
        # a threshold rule compares sides, not values: p-values near 0 are no trivial match
        ({"value": "same_side", "threshold": 0.05}, Paper(value=0.001), Ours(value=0.002), None,
         None),
    ],
)
def test_trivial_agreements_are_labelled(
    rule: dict[str, Any], paper: Paper, ours: Ours, stated: str | None, label: str | None
) -> None:
    assert trivial(rule, paper, ours, stated) == label


def test_a_number_has_one_status_wherever_it_appears() -> None:
    answer = {**VERDICT, "estimate": 0.015, "ci": [-0.005, 0.036], "n_units": 7}
    same = {"claim": "c", "field": "estimate"}
    strict = Entry("Table 3", "delta", Paper(value=-0.024, ci=(-0.12, 0.06), n=7,
                                             verdict="fail"),
                   same, {"verdict": "same", "value": "in_interval"}, None, 3)
    loose = Entry("Table 4 row 4", "delta", Paper(value=-0.026, n=7, verdict="fail"), same,
                  {"verdict": "same", "n": "equal"}, None, 3)
    other = Entry("4.4", "another number", Paper(value=0.3), {"claim": "c", "field": "metric"},
                  {"value": "within", "tolerance": 0.2}, None, 3)
    ev = Evidence({"c": {"name": "c", "experiment": "e"}}, {"c": answer}, {"e": GRID}, {})
    alone = [agreement(e.agree, e.paper, ours_for(e, ev))[0] for e in (strict, loose, other)]
    # opposite signs (+0.015 against -0.024 and -0.026) differ already; the interval too
    assert alone == [DIFFERS, DIFFERS, AGREE]
    sections = (Section("Table 9", None, (strict, loose, other)),)
    text = build_report(sections, ev, source="test")
    rows = [line for line in text.splitlines() if line.startswith("| Table") or
            line.startswith("| 4.4")]
    assert [("differs" in r, "agree" in r) for r in rows] == [(True, False), (True, False),
                                                               (False, True)]
    # a row that would agree alone is told where the same number differs
    lenient = Entry("Table 4 row 4", "delta", Paper(n=7, verdict="fail"), same,
                    {"verdict": "same", "n": "equal"}, None, 3)
    text = build_report((Section("Table 9", None, (strict, lenient)),), ev, source="test")
    row = next(line for line in text.splitlines() if line.startswith("| Table 4 row 4"))
    assert "differs" in row and "as where this number also appears (Table 3:" in row


def test_the_oracle_over_seeds_and_the_plain_class_bit() -> None:
    answers = {
        f"s{k}": {**VERDICT, "metric": {"name": "spearman", "value": v}}
        for k, v in enumerate((0.21, 0.33, 0.25))
    }
    ev = Evidence({n: {"name": n, "experiment": "e"} for n in answers}, answers, {"e": GRID}, {})
    ours = ours_for(entry({"claims": list(answers), "field": "metric_range"}), ev)
    assert ours.value == pytest.approx((0.21 + 0.33 + 0.25) / 3)
    assert ours.text == "mean of 3; 0.210 to 0.330"
    # the plain leave-one-out ridge fit of the class bit against a direct refit per unit
    import numpy as np
    from scipy import stats as scipy_stats
    from sklearn.linear_model import Ridge

    from gate_service.claims.predictors import RIDGE_ALPHA

    units = [unit(y, target=f"t{i}", cls=c) for i, (y, c) in enumerate(
        [(0.1, "arm"), (0.3, "arm"), (0.2, "leg"), (0.6, "leg"), (0.4, "arm"), (0.0, "leg")]
    )]
    spec = {"compute": "loo_fit", "experiment": "e", "measure": "y", "feature": "cls",
            "equals": "arm", "model": "ridge", "seed": 0}
    got = ours_for(entry(spec), evidence(units))
    x = np.array([[1.0 if u["covariates"]["cls"] == "arm" else 0.0] for u in units])
    x = (x - x.mean()) / x.std()
    y = np.array([u["measures"]["y"] for u in units])
    held_out = [
        Ridge(alpha=RIDGE_ALPHA).fit(np.delete(x, i, 0), np.delete(y, i)).predict(x[i : i + 1])[0]
        for i in range(len(y))
    ]
    assert got.n_units == 6
    assert got.value == pytest.approx(float(scipy_stats.spearmanr(held_out, y).statistic))
