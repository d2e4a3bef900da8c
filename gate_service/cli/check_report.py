"""What ``gate check`` says about its verdicts: the explanation of a verdict that is not a
pass, the Markdown summary (a PR comment, the GitHub step summary) and the JUnit XML.

A failed claim is **underpowered** when its design could not have detected the effect it
observed: |estimate - null| < power.mde (the null is the claim's `margin` for
beats_baseline, 0 for a correlation or a mean difference, a variance ratio of 1 for
overdispersion, whose mde is a ratio), or power.mde is null because no effect of any size
could be detected at its n. Its verdict stays ``fail`` (and `expect` is judged against
that word); the explanation says "not shown (underpowered: MDE 0.28 at 812 units)" rather
than reading as a refutation.
"""

from __future__ import annotations

import html
import json
import re
import textwrap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

from schemas import NAME_PATTERN

from ..verdicts import units_needed

NAME = re.compile(NAME_PATTERN)

#: The hidden marker that lets a CI job find (and update) its previous PR comment.
MARKER = "<!-- gate-check -->"
COLUMNS = (
    "",
    "claim",
    "expect",
    "verdict",
    "estimate",
    "CI",
    "strongest baseline",
    "MDE",
    "reason",
)
_UNITS = {"contrast": "pairs", "flatness": "curves"}


@dataclass(frozen=True)
class Outcome:
    """One posted claim: its merged spec, the service's answer, and whether it was expected.

    ``verdict`` is None for a claim that was only registered (``preregister: true``);
    ``ok`` is then None as well. ``refusal`` is the service's reason for refusing a claim
    whose file said ``expect: refused`` (its ``verdict`` is None, ``ok`` True); any other
    refused claim never becomes an Outcome (gate check exits 2).
    """

    claim: Mapping[str, Any]
    answer: Mapping[str, Any]
    ok: bool | None
    refusal: str | None = None

    @property
    def verdict(self) -> Mapping[str, Any] | None:
        return self.answer if "verdict" in self.answer else None

    @property
    def judged(self) -> bool:
        """Whether this outcome was checked against its ``expect`` (a verdict or a refusal)."""
        return self.verdict is not None or self.refusal is not None

    @property
    def word(self) -> str:
        """The judged verdict, or ``refused``."""
        if self.refusal is not None:
            return "refused"
        assert self.verdict is not None
        return judged(self.verdict)


def judged(verdict: Mapping[str, Any]) -> str:
    """The verdict `expect` is compared with: the family-adjusted one for a family member."""
    family = verdict.get("family")
    return str(family["verdict"]) if family else str(verdict["verdict"])


def expected(claim: Mapping[str, Any]) -> str:
    return str(claim.get("expect") or "pass")


def _null(verdict: Mapping[str, Any], claim: Mapping[str, Any]) -> float:
    """The value of the estimate under no effect, on the scale of power.mde."""
    kind = verdict.get("kind") or claim.get("kind")
    if kind == "beats_baseline":
        return float(claim.get("margin") or 0.0)
    if kind == "overdispersion":
        return 1.0
    return 0.0


def _units(verdict: Mapping[str, Any]) -> str:
    return f"{verdict.get('n_units', 0)} {_UNITS.get(str(verdict.get('kind')), 'units')}"


def _refuted(verdict: Mapping[str, Any], claim: Mapping[str, Any]) -> bool:
    """Whether the verdict's interval lies wholly on the side of no effect opposite to
    the claim's (a directional claim, or a beats_baseline below its margin)."""
    ci = verdict.get("ci")
    if not isinstance(ci, list | tuple) or len(ci) != 2 or None in ci:
        return False
    null = _null(verdict, claim)
    kind = verdict.get("kind") or claim.get("kind")
    direction = "greater" if kind == "beats_baseline" else claim.get("direction")
    if direction in ("greater", "positive"):
        return float(ci[1]) < null
    if direction in ("less", "negative"):
        return float(ci[0]) > null
    return False


def underpowered(verdict: Mapping[str, Any], claim: Mapping[str, Any]) -> str | None:
    """"not shown (underpowered: MDE ... at n units)" for an underpowered fail, else None."""
    if judged(verdict) != "fail":
        return None
    power = verdict.get("power")
    if not isinstance(power, Mapping):
        return None
    mde = power.get("mde")
    if mde is None:
        if _refuted(verdict, claim):
            return None  # the interval lies on the other side: the data decided it
        note = str(power.get("note") or "")
        if "any size" in note:
            return (
                f"not shown (underpowered: no effect of any size is detectable at "
                f"{_units(verdict)})"
            )
        return f"not shown (underpowered: no effect is detected 80% of the time at {_units(verdict)})"
    estimate = verdict.get("estimate")
    if estimate is None:
        return None
    null = _null(verdict, claim)
    # overdispersion's mde is a variance ratio: the effect it can detect is mde - 1
    detectable = float(mde) - null if verdict.get("kind") == "overdispersion" else float(mde)
    if abs(float(estimate) - null) >= detectable:
        return None
    return f"not shown (underpowered: MDE {float(mde):.3g} at {_units(verdict)})"


def _family_note(verdict: Mapping[str, Any]) -> str | None:
    """Why a family member's judged verdict differs from its own, or None."""
    family = verdict.get("family")
    if not family or family.get("verdict") == verdict.get("verdict"):
        return None
    adjusted = family.get("p_adjusted")
    p = "no adjusted p" if adjusted is None else f"adjusted p = {adjusted:.3g}"
    return (
        f"family {family.get('name')} ({family.get('correction')}): {p}, "
        f"{verdict.get('verdict')} before adjustment"
    )


def warnings(verdict: Mapping[str, Any]) -> list[str]:
    """The verdict's warnings about its design (e.g. a one-way cluster on crossed data)."""
    return [f"warning: {w}" for w in verdict.get("warnings") or ()]


def explanation(verdict: Mapping[str, Any], claim: Mapping[str, Any]) -> str:
    """Why the verdict is what it is: the reason, after the underpowered and family notes,
    then any warning."""
    parts = [underpowered(verdict, claim), _family_note(verdict), str(verdict.get("reason", ""))]
    return "; ".join([p for p in parts if p] + warnings(verdict))


def explained_lines(verdict: Mapping[str, Any], claim: Mapping[str, Any]) -> list[str]:
    """The indented lines under a claim's line: the explanation of a fail or an
    inconclusive, and every warning whatever the verdict (a pass can carry one too)."""
    texts = warnings(verdict)
    if judged(verdict) in ("fail", "inconclusive", "interim"):
        parts = [underpowered(verdict, claim), _family_note(verdict), verdict.get("reason")]
        texts = ["; ".join(str(p) for p in parts if p), *texts]
    return [
        line
        for text in texts
        for line in textwrap.wrap(text, width=100, initial_indent="     ", subsequent_indent="     ")
    ]


# -- Markdown -----------------------------------------------------------------------------


def cell(text: object) -> str:
    """A table cell: HTML-escaped, ``|`` escaped, newlines as ``<br>``."""
    value = html.escape(str(text), quote=False).replace("|", "\\|")
    return "<br>".join(part.strip() for part in value.splitlines()) if value else " "


def _num(value: Any) -> str:
    return "—" if value is None else f"{float(value):+.3f}"


def _ci(ci: Any) -> str:
    return "—" if not ci else f"[{float(ci[0]):+.3f}, {float(ci[1]):+.3f}]"


def _mde(verdict: Mapping[str, Any]) -> str:
    mde = (verdict.get("power") or {}).get("mde")
    return "—" if mde is None else f"{float(mde):.3f}"


def _row(outcome: Outcome) -> list[str]:
    claim, verdict = outcome.claim, outcome.verdict
    name = str(claim.get("name") or outcome.answer.get("claim"))
    if outcome.refusal is not None:
        note = f"refused by the service (422): {outcome.refusal}"
        return ["✅" if outcome.ok else "❌", name, expected(claim), "refused", "—", "—", "—",
                "—", note]
    if verdict is None:
        version = outcome.answer.get("claim_version")
        note = f"preregistered as version {version}: evaluated once its data exist"
        return ["—", name, expected(claim), "registered", "—", "—", "—", "—", note]
    judged_verdict = judged(verdict)
    if judged_verdict != verdict.get("verdict"):
        judged_verdict = f"{judged_verdict} (family; {verdict.get('verdict')} alone)"
    return [
        "✅" if outcome.ok else "❌",
        name,
        expected(claim),
        judged_verdict,
        _num(verdict.get("estimate")),
        _ci(verdict.get("ci")),
        str(verdict.get("strongest_baseline") or "—"),
        _mde(verdict),
        _with_units_needed(explanation(verdict, claim), verdict, claim),
    ]


def _with_units_needed(text: str, verdict: Mapping[str, Any], claim: Mapping[str, Any]) -> str:
    """The explanation, then what the design needs for 80% power at the observed effect."""
    plan = units_needed.from_verdict(verdict, claim)
    return text if plan is None else f"{text} Units needed: {plan.text()}."


def link(name: object, base_url: str | None) -> str | None:
    """``{base_url}/claims/{name}``, the claim's page, for a valid claim name, else None."""
    if base_url and isinstance(name, str) and NAME.fullmatch(name):
        return f"{base_url.rstrip('/')}/claims/{name}"
    return None


def markdown(
    outcomes: Sequence[Outcome],
    *,
    source: str,
    base_url: str | None = None,
    comparison: Sequence[str] | None = None,
) -> str:
    """The PR-comment-ready summary: marker, a header line, and one table row per claim
    (its name linked to ``{base_url}/claims/{name}`` when a base URL is given).

    With ``comparison`` (the lines `check_compare.section` renders against a baseline
    verdict set), those come first, and the full table follows folded in a
    ``<details>`` block."""
    judged_ = [o for o in outcomes if o.judged]
    mismatches = sum(not o.ok for o in judged_)
    counts = {name: 0 for name in ("pass", "fail", "inconclusive", "descriptive")}
    for o in judged_:
        counts[o.word] = counts.get(o.word, 0) + 1
    outcome = "failed" if mismatches else "passed"
    icon = "❌" if mismatches else "✅"
    tally = ", ".join(f"{n} {word}" for word, n in counts.items())
    registered = len(outcomes) - len(judged_)
    extra = f", {registered} registered only" if registered else ""
    header = (
        f"### {icon} gate check {outcome}: {len(judged_) - mismatches} of {len(judged_)} "
        f"verdicts as expected ({tally}{extra}) · `{' '.join(source.split()).replace('`', '')}`"
    )
    lines = [MARKER, header, ""]
    if comparison is not None:
        lines += comparison
        lines += ["", f"<details><summary>All {len(outcomes)} claims of this run</summary>", ""]
    lines.append("| " + " | ".join(COLUMNS) + " |")
    lines.append("|" + "|".join("---" for _ in COLUMNS) + "|")
    for o in outcomes:
        cells = [cell(c) for c in _row(o)]
        url = link(o.claim.get("name"), base_url)
        if url is not None:
            cells[1] = f"[{cells[1]}]({url})"
        lines.append("| " + " | ".join(cells) + " |")
    if comparison is not None:
        lines += ["", "</details>"]
    return "\n".join(lines) + "\n"


# -- JUnit --------------------------------------------------------------------------------


def junit_xml(outcomes: Sequence[Outcome], elapsed: float) -> ET.ElementTree[ET.Element]:
    """A JUnit testsuite: one testcase per judged claim, a failure for each not as expected,
    whose message carries the verdict, the expectation and the explanation; a claim
    refused as expected is a passing testcase whose output is the refusal."""
    judged_ = [o for o in outcomes if o.judged]
    suite = ET.Element(
        "testsuite",
        name="gate",
        tests=str(len(judged_)),
        failures=str(sum(not o.ok for o in judged_)),
        errors="0",
        time=f"{elapsed:.3f}",
    )
    for o in judged_:
        verdict = o.verdict
        if verdict is None:
            assert o.refusal is not None
            case = ET.SubElement(
                suite, "testcase", classname=f"gate.{o.claim.get('kind')}",
                name=str(o.claim.get("name")),
            )
            ET.SubElement(case, "system-out").text = f"refused (422): {o.refusal}"
            continue
        case = ET.SubElement(
            suite, "testcase", classname=f"gate.{verdict['kind']}", name=str(verdict["claim"])
        )
        if not o.ok:
            failure = ET.SubElement(
                case,
                "failure",
                message=f"verdict {judged(verdict)}, expected {expected(o.claim)}: "
                f"{explanation(verdict, o.claim)}",
            )
            power = verdict.get("power") or {}
            failure.text = "\n".join(
                filter(None, [str(verdict.get("reason", "")), power.get("note")])
            )
        ET.SubElement(case, "system-out").text = json.dumps(verdict, indent=2)
    return ET.ElementTree(suite)


def write_junit(path: Path, outcomes: Sequence[Outcome], elapsed: float) -> None:
    junit_xml(outcomes, elapsed).write(path, encoding="utf-8", xml_declaration=True)
