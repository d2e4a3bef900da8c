"""``gate plan CLAIM_FILE --effect X``: how many independent units a claim needs for 80%
power at effect X, before any data exist (or, with ``--url``, scaled from the claim's
latest verdict on a pilot, under its own scheme; `units_needed`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from producers.client import ServiceRefused

from ..verdicts.units_needed import PlanRefused, before_data, from_verdict
from .check import load_claims
from .connection import add_connection_args, connect
from .errors import CommandError


def _plan(args: argparse.Namespace) -> int:
    claims = load_claims(Path(args.file))
    if not args.effect > 0:
        raise CommandError(f"--effect: must be positive, got {args.effect}")
    if args.url is None:
        for claim in claims:
            try:
                plan = before_data(claim, args.effect, sd=args.sd)
            except (PlanRefused, ValueError) as refused:
                print(f"{claim['name']}: no plan: {refused}")
                continue
            inferred = (
                ""
                if "bootstrap" in claim
                else " (if the gate infers a cluster, crossed or "
                "shared scheme from the experiment's units, it needs more: re-plan from a pilot "
                "with --url)"
            )
            print(f"{claim['name']}: {plan.text()}{inferred}")
        return 0
    with connect(args) as client:
        for claim in claims:
            try:
                history = client.get(f"/claims/{claim['name']}/verdicts", "reading verdicts")
            except ServiceRefused as refused:
                if refused.status != 404:
                    raise
                history = []
            if not history:
                print(f"{claim['name']}: no plan: no verdict on the service yet (post a pilot)")
                continue
            scaled = from_verdict(history[0], claim, args.effect)
            text = scaled.text() if scaled is not None else "no plan: the verdict has no mde"
            print(f"{claim['name']}: {text}")
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "plan",
        help="units needed for 80%% power at an effect, before data (or from a pilot)",
        description="For each claim of FILE: the independent units (per key for cluster, "
        "crossed and shared designs) that give 80%% power at --effect.",
    )
    p.add_argument("file", help="a claims file (YAML or JSON), as gate check reads")
    p.add_argument(
        "--effect",
        type=float,
        required=True,
        help="the effect to detect: a correlation, or a mean difference in outcome units",
    )
    p.add_argument(
        "--sd",
        type=float,
        default=None,
        help="a contrast's sd of paired differences (outcome units), needed before data",
    )
    add_connection_args(p)
    p.set_defaults(handler=_plan)
