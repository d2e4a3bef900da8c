"""The paper's values file (``claims/paper_values.yaml``): its entries, read and checked.

Each entry names where in the paper it is (``ref``), what it is (``label``), the paper's
value (`Paper`), where ours comes from (``ours``, see `.sources`), the rule that decides
"agree" (``agree``, see `.agree`), why a difference is known or likely (``why_differs``),
how many decimals ours is printed with (``digits``) and, for an agreement that holds by
construction, why (``trivial``). A malformed file is one
`CommandError` line before anything is posted.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..claim_file import read_claim_file
from ..errors import CommandError

__all__ = ["COMPUTATIONS", "Entry", "Paper", "Section", "load_values"]

#: Keys an entry's ``agree`` may hold (see `.agree.agreement`).
AGREE_KEYS = frozenset(
    {
        "verdict",
        "value",
        "tolerance",
        "rel_tolerance",
        "threshold",
        "n",
        "interval",
        "ours_above",
        "ours_below",
    }
)
VALUE_RULES = frozenset({"in_interval", "within", "in_interval_or_within", "equal", "same_side"})
#: The descriptive computations `.sources` implements (an entry's ``ours.compute``).
SIMPLE = frozenset({"mean", "median", "se", "fraction_above", "count_above"})
COMPUTATIONS = SIMPLE | {"level_difference", "mean_spearman", "replicate_difference", "loo_fit"}


@dataclass(frozen=True)
class Paper:
    """What the paper reports for one entry."""

    value: float | None = None
    ci: tuple[float, float] | None = None
    n: int | None = None
    verdict: str | None = None
    text: str | None = None
    #: the paper's text lost the sign: an opposite sign is not a difference
    sign_unknown: bool = False


@dataclass(frozen=True)
class Entry:
    ref: str
    label: str
    paper: Paper
    ours: Mapping[str, Any]
    agree: Mapping[str, Any]
    why: str | None
    digits: int
    #: why an agreement here holds by construction (printed beside "agree")
    trivial: str | None = None


@dataclass(frozen=True)
class Section:
    title: str
    note: str | None
    entries: tuple[Entry, ...]


def _pair(value: Any, where: str) -> tuple[float, float] | None:
    if value is None:
        return None
    if not (isinstance(value, list) and len(value) == 2):
        raise CommandError(f"{where}: an interval is a list of two numbers")
    return float(value[0]), float(value[1])


def _entry(raw: Any, where: str) -> Entry:
    if not isinstance(raw, dict):
        raise CommandError(f"{where}: an entry is a mapping")
    missing = {"ref", "label", "paper", "ours", "agree"} - set(raw)
    if missing:
        raise CommandError(f"{where}: missing {sorted(missing)}")
    paper, ours, agree = raw["paper"], raw["ours"], raw["agree"]
    if not isinstance(paper, dict) or not isinstance(ours, dict) or not isinstance(agree, dict):
        raise CommandError(f"{where}: paper, ours and agree are mappings")
    if not ({"claim", "claims", "compute", "not_run"} & set(ours)):
        raise CommandError(f"{where}: ours needs claim, claims, compute or not_run")
    if unknown := set(agree) - AGREE_KEYS:
        raise CommandError(f"{where}: agree: unknown rules {sorted(unknown)}")
    if "value" in agree and agree["value"] not in VALUE_RULES:
        raise CommandError(f"{where}: agree.value must be one of {sorted(VALUE_RULES)}")
    if "compute" in ours and ours["compute"] not in COMPUTATIONS:
        raise CommandError(f"{where}: unknown computation {ours['compute']!r}")
    value = paper.get("value")
    return Entry(
        ref=str(raw["ref"]),
        label=str(raw["label"]),
        paper=Paper(
            value=None if value is None else float(value),
            ci=_pair(paper.get("ci"), where),
            n=paper.get("n"),
            verdict=paper.get("verdict"),
            text=paper.get("text"),
            sign_unknown=bool(paper.get("sign_unknown", False)),
        ),
        ours=ours,
        agree=agree,
        why=raw.get("why_differs"),
        digits=int(raw.get("digits", 3)),
        trivial=raw.get("trivial"),
    )


def load_values(path: Path) -> tuple[Section, ...]:
    """The sections of a values file; a malformed entry is one `CommandError` line."""
    data = read_claim_file(path)
    if not isinstance(data, dict) or not isinstance(data.get("sections"), list):
        raise CommandError(f"{path}: expected a mapping with a list under 'sections'")
    sections = []
    for s, raw in enumerate(data["sections"]):
        if not isinstance(raw, dict) or "title" not in raw or "entries" not in raw:
            raise CommandError(f"{path}: sections[{s}] needs a title and entries")
        entries = tuple(
            _entry(e, f"{path}: {raw['title']}: entries[{i}]") for i, e in enumerate(raw["entries"])
        )
        sections.append(Section(str(raw["title"]), raw.get("note"), entries))
    return tuple(sections)
