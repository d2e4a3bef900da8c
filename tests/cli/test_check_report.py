"""``gate check``'s explanations and reports as pure functions: the underpowered rule, the
Markdown table (parsed back cell by cell), the JUnit failure message."""

from __future__ import annotations

import re
from typing import Any

import pytest

from gate_service.cli.check_report import (
    COLUMNS,
    MARKER,
    Outcome,
    cell,
    explained_lines,
    explanation,
    junit_xml,
    markdown,
    underpowered,
)

_SEPARATOR = re.compile(r"^\|(\s*:?-{3,}:?\s*\|)+$")


def _cells(line: str) -> list[str]:
    assert line.startswith("| ") and line.endswith(" |"), line
    return [c.strip() for c in re.split(r"(?<!\\)\|", line[1:-1])]


def parse_table(text: str) -> tuple[list[str], list[list[str]]]:
    """The one GitHub-flavoured Markdown table in `text`: its header and rows.

    Asserts that it is well formed: a header separator with a cell per column, every
    row with as many cells as the header (``\\|`` is an escaped pipe, not a border),
    and nothing after the table's last row but blank lines.
    """
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    header = _cells(lines[start])
    separator = lines[start + 1]
    assert _SEPARATOR.match(separator), separator
    assert separator.count("---") == len(header)
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            assert not line.strip(), f"text after the table: {line!r}"
            continue
        row = _cells(line)
        assert len(row) == len(header), (line, header)
        rows.append(row)
    return header, rows


def verdict(**fields: Any) -> dict[str, Any]:
    base: dict[str, Any] = {
        "claim": "c", "kind": "contrast", "verdict": "fail", "reason": "the reason",
        "estimate": 0.02, "ci": [-0.01, 0.05], "n_units": 12, "strongest_baseline": None,
        "power": {"mde": 0.05, "note": "an effect smaller than 0.05 ..."}, "family": None,
    }
    return {**base, **fields}


def test_a_fail_whose_effect_is_below_the_mde_is_not_shown_underpowered() -> None:
    assert underpowered(verdict(), {}) == "not shown (underpowered: MDE 0.05 at 12 pairs)"
    assert underpowered(verdict(estimate=-0.049), {}) is not None  # |estimate - 0| < mde
    assert underpowered(verdict(estimate=-0.05), {}) is None  # at the mde: a refutation
    assert underpowered(verdict(estimate=0.3), {}) is None
    assert underpowered(verdict(verdict="pass"), {}) is None
    assert underpowered(verdict(verdict="inconclusive"), {}) is None
    assert underpowered(verdict(estimate=None), {}) is None
    assert underpowered(verdict(power=None), {}) is None


def test_no_detectable_effect_is_underpowered_at_any_estimate() -> None:
    note = "an effect of any size could not be detected with 12 pairs: ..."
    nothing = verdict(estimate=0.9, power={"mde": None, "note": note})
    assert underpowered(nothing, {}) == (
        "not shown (underpowered: no effect of any size is detectable at 12 pairs)"
    )
    # no mde because no effect reaches 80% power (the skewness guard, issue 25 #5)
    capped = verdict(estimate=0.9, power={"mde": None, "note": "no effect is detected 80% ..."})
    assert underpowered(capped, {}) == (
        "not shown (underpowered: no effect is detected 80% of the time at 12 pairs)"
    )


def test_an_interval_on_the_other_side_is_a_refutation_whatever_the_power() -> None:
    capped = {"mde": None, "note": "no effect is detected 80% ..."}
    below = verdict(estimate=-0.06, ci=[-0.09, -0.04], power=capped)
    assert underpowered(below, {"direction": "greater"}) is None
    assert underpowered(below, {"direction": "less"}) is not None  # the claimed side
    assert underpowered(below, {"direction": "nonzero"}) is not None
    gap = verdict(kind="beats_baseline", estimate=-0.2, ci=[-0.3, -0.1], power=capped)
    assert underpowered(gap, {"margin": 0.0}) is None


def test_the_null_is_the_margin_for_beats_baseline_and_a_ratio_of_1_for_overdispersion() -> None:
    gap = verdict(kind="beats_baseline", estimate=0.15, power={"mde": 0.1}, n_units=812)
    assert underpowered(gap, {"margin": 0.0}) is None  # 0.15 from 0 is detectable
    assert underpowered(gap, {"margin": 0.1}) == "not shown (underpowered: MDE 0.1 at 812 units)"
    ratio = verdict(kind="overdispersion", estimate=1.2, power={"mde": 1.5}, n_units=29)
    assert underpowered(ratio, {}) == "not shown (underpowered: MDE 1.5 at 29 units)"
    assert underpowered({**ratio, "estimate": 2.0}, {}) is None


def test_a_family_fail_is_judged_and_explained_by_the_family() -> None:
    family = {"name": "f", "correction": "holm", "verdict": "fail", "p_adjusted": 0.08}
    member = verdict(verdict="pass", estimate=0.3, family=family, reason="CI excludes 0")
    assert explanation(member, {}) == (
        "family f (holm): adjusted p = 0.08, pass before adjustment; CI excludes 0"
    )
    assert explained_lines(member, {}) == [
        "     family f (holm): adjusted p = 0.08, pass before adjustment; CI excludes 0"
    ]
    assert explained_lines(verdict(verdict="pass"), {}) == []


def test_long_explanations_wrap_indented() -> None:
    long = verdict(reason="word " * 60)
    lines = explained_lines(long, {})
    assert len(lines) > 1 and all(line.startswith("     ") and len(line) <= 100 for line in lines)


def test_cells_escape_pipes_newlines_and_html() -> None:
    assert cell("a | b\nc") == "a \\| b<br>c"
    assert cell("p < 0.05 & <b>") == "p &lt; 0.05 &amp; &lt;b&gt;"
    assert cell("") == " "


def test_the_markdown_table_is_well_formed() -> None:
    outcomes = [
        Outcome({"name": "a", "expect": "fail"}, verdict(claim="a", reason="x | y\nz"), True),
        Outcome({"name": "b"}, verdict(claim="b", verdict="pass", estimate=0.4), True),
        Outcome({"name": "c"}, verdict(claim="c", estimate=0.4), False),
        Outcome({"name": "d", "preregister": True}, {"claim": "d", "claim_version": 2}, None),
    ]
    text = markdown(outcomes, source="claims/x.yaml")
    lines = text.splitlines()
    assert lines[0] == MARKER
    assert lines[1] == (
        "### ❌ gate check failed: 2 of 3 verdicts as expected (1 pass, 2 fail, "
        "0 inconclusive, 0 descriptive, 1 registered only) · `claims/x.yaml`"
    )
    header, rows = parse_table(text)
    assert header == list(COLUMNS)
    assert [row[1] for row in rows] == ["a", "b", "c", "d"]
    a = dict(zip(header, rows[0], strict=True))
    assert a["reason"] == "not shown (underpowered: MDE 0.05 at 12 pairs); x \\| y<br>z"
    assert (a[""], a["expect"], a["verdict"], a["estimate"], a["CI"], a["MDE"]) == (
        "✅", "fail", "fail", "+0.020", "[-0.010, +0.050]", "0.050"
    )
    assert rows[2][0] == "❌" and rows[2][-1] == "the reason"  # 0.4 is beyond the mde
    assert rows[3][3] == "registered" and "version 2" in rows[3][-1]
    passed = markdown(outcomes[1:2], source="f.yaml").splitlines()[1]
    assert passed.startswith("### ✅ gate check passed: 1 of 1 verdicts as expected")


@pytest.mark.parametrize("reason", ["a | b", "line one\nline two"])
def test_the_junit_failure_message_carries_the_explanation(reason: str) -> None:
    outcome = Outcome({"name": "c", "expect": "pass"}, verdict(reason=reason), False)
    failure = junit_xml([outcome], 1.0).getroot().find("testcase/failure")
    assert failure is not None
    assert failure.get("message") == (
        f"verdict fail, expected pass: not shown (underpowered: MDE 0.05 at 12 pairs); {reason}"
    )
    assert failure.text is not None and failure.text.startswith(reason)


def test_warnings_are_shown_whatever_the_verdict() -> None:
    warning = "bootstrap: a one-way cluster bootstrap by 'target' on a crossed design"
    passed = {"verdict": "pass", "reason": "it passed", "warnings": [warning]}
    assert explained_lines(passed, {"name": "c"}) == [f"     warning: {warning}"]
    failed = {"verdict": "fail", "reason": "it failed", "warnings": [warning], "power": None}
    lines = explained_lines(failed, {"name": "c", "expect": "fail"})
    assert lines[0].strip().endswith("it failed") and lines[-1] == f"     warning: {warning}"
    assert explained_lines({"verdict": "pass", "reason": "ok"}, {"name": "c"}) == []
