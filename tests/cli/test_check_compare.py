"""``gate check --compare``: the comparison of hand-made verdict sets, line by line, and
the one-line errors for a baseline that cannot be used."""

from __future__ import annotations

import json
import socket
from pathlib import Path
from typing import Any

import pytest

from gate_service.cli.check_compare import (
    Baseline,
    Entry,
    compared_markdown,
    load,
    parse,
    rows,
    verdict_set,
)
from gate_service.cli.check_report import MARKER, Outcome, markdown
from gate_service.cli.errors import CommandError


def verdict(claim: str, word: str, ci: list[float] | None, **fields: Any) -> dict[str, Any]:
    return {
        "claim": claim, "kind": "contrast", "verdict": word, "reason": "r", "estimate": 0.1,
        "ci": ci, "n_units": 10, "strongest_baseline": None, "power": None, "family": None,
        **fields,
    }


def outcome(claim: str, word: str, ci: list[float] | None, **fields: Any) -> Outcome:
    return Outcome({"name": claim, "expect": word}, verdict(claim, word, ci, **fields), True)


BASE = {
    "verdicts": [
        verdict("kept", "pass", [0.1, 0.3]),
        verdict("flipped", "pass", [0.05, 0.2]),
        verdict("dropped", "fail", [-0.2, 0.01]),
        verdict("moved", "inconclusive", [-0.5, 0.5]),
    ],
    "summary": {"pass": 2, "fail": 1, "inconclusive": 1},
}
THIS = [
    outcome("kept", "pass", [0.12, 0.31]),
    outcome("moved", "inconclusive", [-0.4, 0.45]),
    outcome("flipped", "fail", [-0.1, 0.02]),
    outcome("added", "pass", [0.2, 0.4]),
]


def test_changes_come_first_then_new_then_removed_then_unchanged() -> None:
    base = parse(BASE, "base.json")
    assert [(r.claim, r.change) for r in rows(THIS, base)] == [
        ("flipped", "changed"), ("added", "new"), ("dropped", "removed"),
        ("kept", "unchanged"), ("moved", "unchanged"),
    ]


def test_the_markdown_lists_changes_first_with_both_intervals() -> None:
    text = compared_markdown(THIS, parse(BASE, "base.json"), source="claims/x.yaml",
                             base_url="https://gate.example/")
    lines = text.splitlines()
    assert lines[0] == MARKER
    assert lines[1].startswith("### ✅ gate check passed: 4 of 4 verdicts as expected")
    link = "https://gate.example/claims"
    assert lines[2:21] == [
        "",
        "Compared with `base.json`: 1 changed, 1 new, 1 removed, 2 unchanged.",
        "",
        "#### Verdict changes",
        "",
        "| claim | base verdict → this verdict | base CI → this CI |",
        "|---|---|---|",
        f"| [flipped]({link}/flipped) | pass → fail | [+0.050, +0.200] → [-0.100, +0.020] |",
        f"| [added]({link}/added) | new → pass | — → [+0.200, +0.400] |",
        f"| [dropped]({link}/dropped) | fail → removed | [-0.200, +0.010] → — |",
        "",
        "#### Unchanged",
        "",
        "| claim | verdict | base CI → this CI |",
        "|---|---|---|",
        f"| [kept]({link}/kept) | pass | [+0.100, +0.300] → [+0.120, +0.310] |",
        f"| [moved]({link}/moved) | inconclusive | [-0.500, +0.500] → [-0.400, +0.450] |",
        "",
        "<details><summary>All 4 claims of this run</summary>",
    ]
    # then the full table, in file order, each claim linked to its page, and the fold closes
    table = [line for line in lines[21:] if line.startswith("| ")]
    assert [line.split(" | ")[1] for line in table[1:]] == [
        f"[{n}]({link}/{n})" for n in ("kept", "moved", "flipped", "added")
    ]
    assert lines[-1] == "</details>"


def test_no_change_says_so_and_without_compare_the_table_is_as_before() -> None:
    same = {"verdicts": [verdict("kept", "pass", [0.1, 0.3])]}
    text = compared_markdown(THIS[:1], parse(same, "b.json"), source="x.yaml")
    assert "No verdict changed." in text.splitlines()
    assert "| kept | pass | [+0.100, +0.300] → [+0.120, +0.310] |" in text.splitlines()
    plain = markdown(THIS[:1], source="x.yaml").splitlines()
    assert plain[3].startswith("|  | claim |") and "<details>" not in "\n".join(plain)


def test_a_family_member_is_compared_by_its_adjusted_verdict() -> None:
    family = {"name": "f", "correction": "holm", "verdict": "fail", "p_adjusted": 0.08}
    base = parse({"verdicts": [verdict("m", "pass", [0.1, 0.2], family=family)]}, "b")
    assert base.entries == {"m": Entry("fail", (0.1, 0.2))}
    this = [outcome("m", "pass", [0.1, 0.2])]
    assert [r.change for r in rows(this, base)] == ["changed"]


def test_refusals_and_registrations_are_verdicts_of_their_own() -> None:
    refused = Outcome({"name": "r", "expect": "refused"}, {"claim": "r"}, True, "no volume control")
    registered = Outcome({"name": "p"}, {"claim": "p", "claim_version": 1}, None)
    written = verdict_set([THIS[0], refused, registered])
    assert written == {
        "verdicts": [verdict("kept", "pass", [0.12, 0.31])],
        "refused": [{"claim": "r", "reason": "no volume control"}],
        "registered": ["p"],
    }
    base = parse(json.loads(json.dumps(written)), "b")
    assert base.entries == {"kept": Entry("pass", (0.12, 0.31)), "r": Entry("refused", None)}
    found = rows([THIS[0], refused, registered], base)
    assert [(r.claim, r.change) for r in found] == [
        ("p", "new"), ("kept", "unchanged"), ("r", "unchanged")
    ]


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("{", "--compare {path}: not JSON (line 1, column 2: Expecting property name enclosed "
              "in double quotes)"),
        ("[]", '--compare {path}: expected the JSON of `gate check --json` or GET /verdicts (an '
               'object with a "verdicts" list)'),
        ('{"verdicts": {}}', '--compare {path}: expected the JSON of `gate check --json` or GET '
                             '/verdicts (an object with a "verdicts" list)'),
        ('{"verdicts": [{"claim": "a"}]}',
         '--compare {path}: verdicts[0] has no "claim" and "verdict" strings'),
        ('{"verdicts": [], "refused": [3]}', '--compare {path}: refused[0] has no "claim" string'),
    ],
)
def test_a_baseline_that_is_no_verdict_set_is_one_line(
    tmp_path: Path, content: str, message: str
) -> None:
    path = tmp_path / "base.json"
    path.write_text(content)
    with pytest.raises(CommandError) as caught:
        load(str(path))
    assert str(caught.value) == message.format(path=path)


def test_an_unreadable_baseline_file_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(CommandError) as caught:
        load(str(tmp_path / "missing.json"))
    assert str(caught.value) == (
        f"--compare {tmp_path / 'missing.json'}: cannot read it: No such file or directory"
    )
    with pytest.raises(CommandError) as caught:
        load(str(tmp_path))
    assert str(caught.value) == f"--compare {tmp_path}: cannot read it: Is a directory"


def test_a_baseline_url_nobody_answers_is_one_line() -> None:
    with socket.socket() as s:  # a loopback port that was free a moment ago
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    url = f"http://127.0.0.1:{port}/verdicts"
    with pytest.raises(CommandError) as caught:
        load(url)
    assert str(caught.value).startswith(f"--compare {url}: no answer (ConnectError: ")
    assert "\n" not in str(caught.value)


def test_the_baseline_keeps_its_label() -> None:
    assert parse({"verdicts": []}, "https://x/verdicts") == Baseline("https://x/verdicts", {})
