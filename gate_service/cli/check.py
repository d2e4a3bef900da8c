"""``gate check``: post every claim of a file, print one line each, set the exit code.

Exit status: 0 when every verdict equals its ``expect`` (or passes where none is
given), 1 when one does not, 2 when the file, the connection or a claim is invalid.
A claim in a family is judged by its family-adjusted verdict.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

import yaml
from pydantic import TypeAdapter, ValidationError

from schemas import ClaimSpec

from .connection import add_connection_args, connect
from .errors import CommandError

CLAIMS: TypeAdapter[ClaimSpec] = TypeAdapter(ClaimSpec)
EXIT_OK, EXIT_MISMATCH, EXIT_INVALID = 0, 1, 2


def load_claims(path: Path) -> list[dict[str, Any]]:
    """Claims from YAML or JSON: ``{claims: [...], defaults: {...}}`` or a bare list."""
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise CommandError(f"{path}: cannot read the claim file: {exc}") from exc
    defaults: dict[str, Any] = {}
    if isinstance(data, dict):
        defaults = data.get("defaults") or {}
        unknown = sorted(set(data) - {"claims", "defaults"})
        if unknown:
            raise CommandError(f"{path}: unknown top-level fields {unknown}")
        data = data.get("claims")
    if not isinstance(data, list) or not data or not isinstance(defaults, dict):
        raise CommandError(f"{path}: expected a non-empty list under 'claims'")
    claims = []
    for index, entry in enumerate(data):
        if not isinstance(entry, dict):
            raise CommandError(f"{path}: claims[{index}] is not a mapping")
        merged = {**defaults, **entry}
        try:
            CLAIMS.validate_python(merged)
        except ValidationError as exc:
            first = exc.errors()[0]
            where = ".".join(str(p) for p in first["loc"])
            name = entry.get("name", f"claims[{index}]")
            raise CommandError(f"{path}: claim {name}: {where}: {first['msg']}") from exc
        claims.append(merged)
    names = [c["name"] for c in claims]
    if len(set(names)) != len(names):
        raise CommandError(
            f"{path}: claim names repeat: {sorted(n for n in set(names) if names.count(n) > 1)}"
        )
    return claims


def _fmt(value: float | None) -> str:
    return "—" if value is None else f"{value:+.3f}"


def judged(verdict: dict[str, Any]) -> str:
    family = verdict.get("family")
    return str(family["verdict"]) if family else str(verdict["verdict"])


def _mde(verdict: dict[str, Any]) -> str:
    """The minimum detectable effect of the claim's design (``power.mde``), or —."""
    mde = (verdict.get("power") or {}).get("mde")
    return "—" if mde is None else f"{mde:.3f}"


def line(verdict: dict[str, Any], ok: bool | None) -> str:
    """One claim's line; ``ok`` None when no expectation is being checked."""
    ci = verdict.get("ci")
    interval = f"[{ci[0]:+.3f}, {ci[1]:+.3f}]" if ci else "—"
    expect = verdict.get("expect") or "pass"
    return (
        f"{'    ' if ok is None else 'ok  ' if ok else 'FAIL'} {verdict['claim']:<36} {judged(verdict):<12} "
        f"est {_fmt(verdict.get('estimate')):>7} CI {interval:<18} mde {_mde(verdict):>5} "
        f"vs {verdict.get('strongest_baseline') or '—':<13}"
        + ("" if ok is None else f" expect {expect}")
    )


def junit(path: Path, results: Sequence[tuple[dict[str, Any], bool]], elapsed: float) -> None:
    failures = sum(not ok for _, ok in results)
    suite = ET.Element(
        "testsuite",
        name="gate",
        tests=str(len(results)),
        failures=str(failures),
        errors="0",
        time=f"{elapsed:.3f}",
    )
    for verdict, ok in results:
        case = ET.SubElement(
            suite, "testcase", classname=f"gate.{verdict['kind']}", name=verdict["claim"]
        )
        if not ok:
            failure = ET.SubElement(
                case,
                "failure",
                message=f"verdict {judged(verdict)}, expected {verdict.get('expect') or 'pass'}",
            )
            failure.text = verdict["reason"]
        ET.SubElement(case, "system-out").text = json.dumps(verdict, indent=2)
    ET.ElementTree(suite).write(path, encoding="utf-8", xml_declaration=True)


def check(args: argparse.Namespace) -> int:
    import time

    started = time.monotonic()
    claims = load_claims(Path(args.file))
    results: list[tuple[dict[str, Any], bool]] = []
    # a refused claim or a lost service (ServiceRefused / ServiceError) is exit 2, via main
    with connect(args, retries=args.retries) as client:
        client.health()
        for claim in claims:
            verdict = client.post("/claims", f"claim {claim['name']}", claim)
            if "verdict" not in verdict:  # preregistered only: nothing to judge yet
                print(f"reg  {claim['name']:<36} registered (version {verdict['claim_version']})")
                continue
            ok = judged(verdict) == (claim.get("expect") or "pass")
            results.append((verdict, ok))
            print(line(verdict, ok))
    if args.junit:
        junit(Path(args.junit), results, time.monotonic() - started)
    mismatches = sum(not ok for _, ok in results)
    print(f"{len(results) - mismatches} of {len(results)} verdicts as expected", file=sys.stderr)
    return EXIT_MISMATCH if mismatches else EXIT_OK


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    c = sub.add_parser("check", help="post a claim file and gate on the verdicts (CI)")
    c.add_argument("file", help="a YAML or JSON claim file")
    c.add_argument("--junit", default=None, help="also write a JUnit XML report here")
    c.add_argument("--retries", type=int, default=3)
    add_connection_args(c)
    c.set_defaults(handler=check)
