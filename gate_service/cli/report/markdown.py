"""The report as Markdown: one table per table and section of the paper, then every claim.

Nothing in it depends on the moment, the machine or a path: the same values, claims and
data give the same text, byte for byte.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..check import judged
from .agree import AGREE, DIFFERS, NOT_RUN, agreement, rule_text
from .sources import Evidence, Ours, ours_for
from .values import Entry, Paper, Section

__all__ = ["build_report"]


def _num(value: float, digits: int) -> str:
    """``value`` to ``digits`` decimals; a negative number rounded to zero loses its sign."""
    text = f"{value:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0.0 else text


def _paper_num(value: float) -> str:
    """A paper's number as short as it reads (``-0.19``, ``413.3``, ``783``)."""
    return f"{value:g}"


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def paper_cell(paper: Paper) -> str:
    parts = []
    if paper.value is not None:
        parts.append(_paper_num(paper.value))
    if paper.ci is not None:
        parts.append(f"[{_paper_num(paper.ci[0])}, {_paper_num(paper.ci[1])}]")
    if paper.n is not None:
        parts.append(f"n = {paper.n}")
    if paper.verdict is not None:
        parts.append(paper.verdict)
    if paper.text:
        parts.append(paper.text)
    return _cell(", ".join(parts) or "—")


def ours_cell(ours: Ours, digits: int) -> str:
    parts = []
    counted = ours.text is not None and ours.value is not None and ours.value.is_integer()
    if ours.value is not None and not counted:  # a count says itself in its text ("3 of 7")
        parts.append(_num(float(ours.value), digits))
    if ours.ci is not None:
        parts.append(f"[{_num(ours.ci[0], digits)}, {_num(ours.ci[1], digits)}]")
    if ours.text and ours.verdict != "refused":
        parts.append(ours.text)
    if ours.n_units is not None and ours.value is not None and not counted:
        parts.append(f"n = {ours.n_units}")
    if ours.value is None and ours.missing and ours.ran:
        parts.append("no value")
    return _cell(", ".join(parts) or "—")


def verdict_cell(ours: Ours) -> str:
    if ours.verdict == "refused":
        return _cell(f"refused: {ours.text}")
    return ours.verdict or "—"


HEADER = ("what", "paper", "ours (value, interval, n units)", "verdict", "agree?", "why")


def _row(entry: Entry, evidence: Evidence) -> tuple[list[str], str]:
    ours = ours_for(entry, evidence)
    outcome, failed = agreement(entry.agree, entry.paper, ours)
    if outcome == NOT_RUN:
        why = ours.missing or ""
    elif outcome == DIFFERS:
        bits = [failed]
        if ours.missing and ours.missing != "refused":
            bits.append(ours.missing)
        if entry.why:
            bits.append(entry.why)
        why = "; ".join(b for b in bits if b)
    else:
        why = ""
    label = f"{entry.ref}: {entry.label}"
    cells = [
        label,
        paper_cell(entry.paper),
        ours_cell(ours, entry.digits),
        verdict_cell(ours),
        f"{outcome} (rule: {rule_text(entry.agree)})" if outcome != NOT_RUN else outcome,
        why,
    ]
    return [_cell(c) for c in cells], outcome


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


def _claims_table(evidence: Evidence) -> list[str]:
    rows = []
    for name, claim in evidence.claims.items():
        answer = evidence.answers[name]
        expect = claim.get("expect") or "pass"
        if not evidence.units.get(claim["experiment"]):
            rows.append(
                [
                    name,
                    claim["experiment"],
                    expect,
                    "not run",
                    "—",
                    "—",
                    f"no rows of {claim['experiment']} in the data",
                ]
            )
            continue
        if "refused" in answer:
            rows.append(
                [
                    name,
                    claim["experiment"],
                    expect,
                    "refused",
                    "—",
                    "—",
                    _cell(str(answer["refused"])),
                ]
            )
            continue
        ci = answer.get("ci")
        est = answer.get("estimate")
        rows.append(
            [
                name,
                claim["experiment"],
                expect,
                judged(answer),
                "—"
                if est is None
                else _num(float(est), 3)
                + ("" if not ci else f" [{_num(ci[0], 3)}, {_num(ci[1], 3)}]"),
                str(answer.get("n_units")),
                _cell(str(answer.get("reason") or "")),
            ]
        )
    return _table(
        ("claim", "experiment", "expect", "verdict", "estimate [CI]", "n units", "reason"), rows
    )


def build_report(sections: Sequence[Section], evidence: Evidence, *, source: str) -> str:
    """The Markdown report: deterministic in its inputs (no time, path or version)."""
    body: list[str] = []
    counts = {AGREE: 0, DIFFERS: 0, NOT_RUN: 0}
    for section in sections:
        body += ["", f"## {section.title}", ""]
        if section.note:
            body += [" ".join(str(section.note).split()), ""]
        rows = []
        for entry in section.entries:
            cells, outcome = _row(entry, evidence)
            counts[outcome] += 1
            rows.append(cells)
        body += _table(HEADER, rows)
    data = [
        f"`{name}` {len(units)} units" for name, units in sorted(evidence.units.items()) if units
    ]
    head = [
        "# Reproduction: the paper's numbers beside ours",
        "",
        "Generated by `gate report` (regenerate with `gate report --data data/`; the test "
        "suite fails when this file differs from what the committed data give). The paper's "
        "values and where each of ours comes from: `gate_service/cli/claims/paper_values.yaml`; "
        "the claims: `gate_service/cli/claims/paper.yaml`, evaluated through `POST /claims` on "
        f"{source}. Minus signs lost from the paper's text are restored from the sense of the "
        "sentence (noted where a sign is uncertain).",
        "",
        "Data: " + (", ".join(data) if data else "none") + ".",
        "",
        '"agree?" applies the entry\'s rule, stated beside the outcome: all of its conditions '
        'must hold. "not run": the claim, the experiment or its data are not in this '
        "project yet (the reason says which).",
        "",
        f"**{counts[AGREE]} agree, {counts[DIFFERS]} differ, {counts[NOT_RUN]} not run.**",
    ]
    tail = ["", "## Every claim of the claim file", ""] + _claims_table(evidence)
    return "\n".join(head + body + tail) + "\n"
