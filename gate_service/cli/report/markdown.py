"""The report as Markdown: one table per table and section of the paper, then every claim.

Nothing in it depends on the moment, the machine or a path: the same values, claims and
data give the same text, byte for byte.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, replace

from ..check import judged
from .agree import AGREE, DIFFERS, NO_VERDICT, NOT_RUN, agreement, rule_text, trivial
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
    if ours.evaluated_verdict and ours.evaluated_verdict != ours.verdict:
        return f"{ours.verdict} ({ours.evaluated_verdict} as evaluated; control not passed)"
    return ours.verdict or "—"


HEADER = ("what", "paper", "ours (value, interval, n units)", "verdict", "agree?", "why")


@dataclass(frozen=True)
class Judged:
    """One entry with our value and its agreement, before a number's places are joined."""

    entry: Entry
    ours: Ours
    outcome: str
    failed: str


def _judge(entry: Entry, evidence: Evidence) -> Judged:
    ours = ours_for(entry, evidence)
    outcome, failed = agreement(entry.agree, entry.paper, ours)
    return Judged(entry, ours, outcome, failed)


def number_key(entry: Entry, ours: Ours) -> str:
    """What identifies one of our numbers, whatever the entry's label or rule: the claim(s)
    it comes from and its value as printed (so a verdict's estimate and the same gap read
    from its baselines are one number), else where it comes from (the computation)."""
    source = entry.ours.get("claim") or entry.ours.get("claims")
    if source is not None and ours.value is not None:
        return json.dumps([source, _num(float(ours.value), entry.digits)], default=str)
    return json.dumps(entry.ours, sort_keys=True, default=str)


def one_status(judged: Sequence[Judged]) -> list[Judged]:
    """Each entry with one status for every entry that shows the same number (`number_key`):
    differs where any of them differs (saying where), else no verdict where any has none,
    else agree."""
    places: dict[str, list[Judged]] = {}
    for j in judged:
        places.setdefault(number_key(j.entry, j.ours), []).append(j)
    out = []
    for j in judged:
        group = places[number_key(j.entry, j.ours)]
        if len(group) == 1 or j.outcome == NOT_RUN:
            out.append(j)
            continue
        others = [g for g in group if g is not j]
        differing = [g for g in others if g.outcome == DIFFERS]
        if j.outcome != DIFFERS and differing:
            where = "; ".join(f"{g.entry.ref}: {g.failed}" for g in differing)
            out.append(replace(j, outcome=DIFFERS, failed=f"as where this number also appears ({where})"))
        elif j.outcome == AGREE and any(g.outcome == NO_VERDICT for g in others):
            blocked = next(g for g in others if g.outcome == NO_VERDICT)
            out.append(replace(j, outcome=NO_VERDICT, failed=blocked.failed))
        else:
            out.append(j)
    return out


def _row(j: Judged) -> list[str]:
    entry, ours, outcome, failed = j.entry, j.ours, j.outcome, j.failed
    if outcome == NOT_RUN:
        why = ours.missing or ""
    elif outcome == DIFFERS:
        bits = [failed]
        if ours.missing and ours.missing != "refused":
            bits.append(ours.missing)
        if entry.why:
            bits.append(entry.why)
        why = "; ".join(b for b in bits if b)
    elif outcome == NO_VERDICT:
        why = failed
    else:
        why = ""
    label = f"{entry.ref}: {entry.label}"
    status = outcome
    if outcome == AGREE:
        note = trivial(entry.agree, entry.paper, ours, entry.trivial)
        status = f"agree, trivially: {note}" if note else AGREE
    cells = [
        label,
        paper_cell(entry.paper),
        ours_cell(ours, entry.digits),
        verdict_cell(ours),
        f"{status} (rule: {rule_text(entry.agree)})" if outcome != NOT_RUN else outcome,
        why,
    ]
    return [_cell(c) for c in cells]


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
        shown = judged(answer)
        control = answer.get("control")
        if control and control.get("verdict") != answer.get("verdict"):
            shown = f"{shown} ({control['verdict']} as evaluated; control not passed)"
        rows.append(
            [
                name,
                claim["experiment"],
                expect,
                shown,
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
    counts = {AGREE: 0, DIFFERS: 0, NO_VERDICT: 0, NOT_RUN: 0}
    judged_entries = one_status([_judge(e, evidence) for s in sections for e in s.entries])
    by_entry = iter(judged_entries)
    n_trivial = 0
    for section in sections:
        body += ["", f"## {section.title}", ""]
        if section.note:
            body += [" ".join(str(section.note).split()), ""]
        rows = []
        for _ in section.entries:
            j = next(by_entry)
            counts[j.outcome] += 1
            if j.outcome == AGREE and trivial(j.entry.agree, j.entry.paper, j.ours, j.entry.trivial):
                n_trivial += 1
            rows.append(_row(j))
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
        "must hold, and four more hold everywhere: where the paper gives a verdict, ours "
        "(as evaluated) must be it; values of opposite signs never agree (unless the "
        "paper's sign is not readable); where the paper's interval excludes 0, ours must "
        "exclude it on the same side; and an agreement on fail counts only when the "
        "claim's positive control passed, else it reads \"no verdict: control not "
        'passed". A number that appears in several places has one status in all of them '
        "(the strictest). An agreement that says little is labelled \"agree, trivially\" "
        'with why ("both near 0": both within 0.05 of 0; "both intervals contain 0"; or '
        'an agreement by construction). "not run": the claim, the experiment or its data '
        "are not in this project yet (the reason says which).",
        "",
        f"**{counts[AGREE]} agree ({n_trivial} of them trivially), {counts[DIFFERS]} differ, "
        f"{counts[NO_VERDICT]} no verdict (control not passed), {counts[NOT_RUN]} not run.**",
    ]
    tail = ["", "## Every claim of the claim file", ""] + _claims_table(evidence)
    return "\n".join(head + body + tail + _closing(sections, judged_entries)) + "\n"


def _closing(sections: Sequence[Section], judged_entries: Sequence[Judged]) -> list[str]:
    """The closing note: every Table 2-4 number and verdict beside the paper's, one line
    each, with its one status."""
    by_entry = iter(judged_entries)
    lines = [
        "",
        "## Closing note: Tables 2-4, ours beside the paper's",
        "",
        "Whatever the verdicts, this is what the committed data give for each number of the "
        "paper's Tables 2-4 (the tables above say why each differs).",
        "",
    ]
    for section in sections:
        shown = section.title.startswith("Table")
        for _ in section.entries:
            j = next(by_entry)
            if not shown:
                continue
            status = j.outcome
            if status == AGREE:
                note = trivial(j.entry.agree, j.entry.paper, j.ours, j.entry.trivial)
                status = f"agree, trivially: {note}" if note else AGREE
            lines.append(
                f"- {_cell(j.entry.ref)}, {_cell(j.entry.label)}: paper "
                f"{paper_cell(j.entry.paper)}; ours {ours_cell(j.ours, j.entry.digits)} "
                f"({verdict_cell(j.ours)}): **{status}**."
            )
    return lines
