"""``gate check --compare FILE|URL``: this run's verdicts beside a baseline verdict set.

The baseline is the JSON ``gate check --json`` writes or ``GET /verdicts`` answers (an
object with a ``verdicts`` list; ``gate check --json`` adds ``refused``), read from a file
or fetched from an http(s) URL. A claim is compared by its name and its judged verdict
(the family-adjusted one for a family member, as ``expect`` is judged). The Markdown lists
the verdict changes first (a claim whose verdict differs, then new claims, then claims
the baseline has and this run lacks), then the unchanged ones, each with its interval
before and after. The comparison never changes the exit code: this run's verdicts do.

A baseline that cannot be read, is not JSON or is not a verdict set is one
``--compare ...`` error line (exit 2), before any claim is posted.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx

from .check_report import Outcome, cell, judged, link, markdown
from .errors import CommandError

OPTION = "--compare"
#: Seconds to wait for a baseline URL.
FETCH_TIMEOUT_S = 30.0


@dataclass(frozen=True)
class Entry:
    """One claim of a verdict set: its judged verdict (or ``refused`` / ``registered``)
    and its interval, if any."""

    verdict: str
    ci: tuple[float, float] | None


@dataclass(frozen=True)
class Baseline:
    label: str
    entries: dict[str, Entry]


def _interval(ci: Any) -> tuple[float, float] | None:
    if isinstance(ci, Sequence) and not isinstance(ci, str) and len(ci) == 2:
        low, high = ci
        if all(isinstance(v, int | float) and not isinstance(v, bool) for v in (low, high)):
            return float(low), float(high)
    return None


def parse(data: Any, label: str) -> Baseline:
    """A verdict set from decoded JSON; anything else is one ``--compare`` error line."""
    expected = (
        'expected the JSON of `gate check --json` or GET /verdicts (an object with a '
        '"verdicts" list)'
    )
    if not isinstance(data, Mapping) or not isinstance(data.get("verdicts"), list):
        raise CommandError(f"{OPTION} {label}: {expected}")
    entries: dict[str, Entry] = {}
    for index, item in enumerate(data["verdicts"]):
        if (
            not isinstance(item, Mapping)
            or not isinstance(item.get("claim"), str)
            or not isinstance(item.get("verdict"), str)
            or not (item.get("family") is None or isinstance(item["family"], Mapping))
        ):
            raise CommandError(
                f'{OPTION} {label}: verdicts[{index}] has no "claim" and "verdict" strings'
            )
        entries[item["claim"]] = Entry(judged(item), _interval(item.get("ci")))
    for index, item in enumerate(data.get("refused") or ()):
        if not isinstance(item, Mapping) or not isinstance(item.get("claim"), str):
            raise CommandError(f'{OPTION} {label}: refused[{index}] has no "claim" string')
        entries[item["claim"]] = Entry("refused", None)
    return Baseline(label, entries)


def load(source: str, token: str | None = None) -> Baseline:
    """The baseline at ``source``: an http(s) URL (``token`` as a bearer token, when given)
    or a file path."""
    if source.startswith(("http://", "https://")):
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        try:
            response = httpx.get(source, headers=headers, timeout=FETCH_TIMEOUT_S)
        except (httpx.HTTPError, ValueError) as exc:
            raise CommandError(f"{OPTION} {source}: no answer ({type(exc).__name__}: {exc})") from exc
        if response.status_code != 200:
            raise CommandError(f"{OPTION} {source}: HTTP {response.status_code}, expected 200")
        text = response.text
    else:
        try:
            text = Path(source).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            why = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
            raise CommandError(f"{OPTION} {source}: cannot read it: {why}") from exc
    try:
        data = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        where = (
            f"line {exc.lineno}, column {exc.colno}: {exc.msg}"
            if isinstance(exc, json.JSONDecodeError)
            else "nested too deep"
        )
        raise CommandError(f"{OPTION} {source}: not JSON ({where})") from exc
    return parse(data, source)


def current(outcomes: Sequence[Outcome]) -> dict[str, Entry]:
    """This run's verdict set, by claim name."""
    entries: dict[str, Entry] = {}
    for o in outcomes:
        name = str(o.claim.get("name"))
        if o.refusal is not None:
            entries[name] = Entry("refused", None)
        elif o.verdict is not None:
            entries[name] = Entry(o.word, _interval(o.verdict.get("ci")))
        else:
            entries[name] = Entry("registered", None)
    return entries


def _ci(entry: Entry | None) -> str:
    if entry is None or entry.ci is None:
        return "—"
    return f"[{entry.ci[0]:+.3f}, {entry.ci[1]:+.3f}]"


@dataclass(frozen=True)
class Row:
    claim: str
    base: Entry | None
    this: Entry | None

    @property
    def change(self) -> str:
        if self.base is None:
            return "new"
        if self.this is None:
            return "removed"
        return "changed" if self.base.verdict != self.this.verdict else "unchanged"


def rows(outcomes: Sequence[Outcome], baseline: Baseline) -> list[Row]:
    """Changed verdicts (file order), new claims, removed claims (baseline order), then
    the unchanged ones (file order)."""
    this = current(outcomes)
    every = [Row(name, baseline.entries.get(name), entry) for name, entry in this.items()]
    every += [Row(name, entry, None) for name, entry in baseline.entries.items() if name not in this]
    order = {"changed": 0, "new": 1, "removed": 2, "unchanged": 3}
    return sorted(every, key=lambda r: order[r.change])  # stable: file order within each


def _name(claim: str, link: str | None) -> str:
    return f"[{cell(claim)}]({link})" if link else cell(claim)


def section(outcomes: Sequence[Outcome], baseline: Baseline, links: Mapping[str, str]) -> list[str]:
    """The comparison's Markdown lines: a count line, the changes table, the unchanged table."""
    found = rows(outcomes, baseline)
    counts = {k: sum(r.change == k for r in found) for k in ("changed", "new", "removed", "unchanged")}
    label = " ".join(baseline.label.split()).replace("`", "")
    lines = [
        f"Compared with `{label}`: {counts['changed']} changed, {counts['new']} new, "
        f"{counts['removed']} removed, {counts['unchanged']} unchanged.",
        "",
        "#### Verdict changes",
        "",
    ]
    changes = [r for r in found if r.change != "unchanged"]
    if changes:
        lines += ["| claim | base verdict → this verdict | base CI → this CI |", "|---|---|---|"]
        for r in changes:
            before = r.base.verdict if r.base else "new"
            after = r.this.verdict if r.this else "removed"
            lines.append(
                f"| {_name(r.claim, links.get(r.claim))} | {cell(before)} → {cell(after)} "
                f"| {_ci(r.base)} → {_ci(r.this)} |"
            )
    else:
        lines.append("No verdict changed.")
    unchanged = [r for r in found if r.change == "unchanged"]
    if unchanged:
        lines += ["", "#### Unchanged", "", "| claim | verdict | base CI → this CI |", "|---|---|---|"]
        for r in unchanged:
            assert r.this is not None
            lines.append(
                f"| {_name(r.claim, links.get(r.claim))} | {cell(r.this.verdict)} "
                f"| {_ci(r.base)} → {_ci(r.this)} |"
            )
    return lines


def compared_markdown(
    outcomes: Sequence[Outcome], baseline: Baseline, *, source: str, base_url: str | None = None
) -> str:
    """`check_report.markdown` with the comparison first (each claim linked to its page
    under ``base_url``, a removed one too), the full table folded after it."""
    links: dict[str, str] = {}
    for name in [*(o.claim.get("name") for o in outcomes), *baseline.entries]:
        url = link(name, base_url)
        if url is not None:
            links.setdefault(str(name), url)
    return markdown(
        outcomes, source=source, base_url=base_url,
        comparison=section(outcomes, baseline, links),
    )


def verdict_set(outcomes: Sequence[Outcome]) -> dict[str, Any]:
    """What ``gate check --json`` writes: this run's verdicts in the shape of GET /verdicts'
    ``verdicts``, the refusals it expected, and the claims only registered."""
    return {
        "verdicts": [dict(o.verdict) for o in outcomes if o.verdict is not None],
        "refused": [
            {"claim": str(o.claim.get("name")), "reason": o.refusal}
            for o in outcomes
            if o.refusal is not None
        ],
        "registered": [
            str(o.claim.get("name")) for o in outcomes if o.verdict is None and o.refusal is None
        ],
    }
