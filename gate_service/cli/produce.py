"""``gate produce``: run a producer's plan against a service (HTTP only)."""

from __future__ import annotations

import argparse
import os

from .connection import add_connection_args, connect


def produce(args: argparse.Namespace) -> int:
    from producers.runner import run_producer

    # an unknown producer or plan, a refusal or a lost service is exit 2, via main
    with connect(args, retries=args.retries) as client:
        summary = run_producer(
            args.name,
            args.plan,
            client,
            workers=args.workers,
            batch_rows=args.batch_rows,
            progress=not args.quiet,
        )
    print(summary.line())
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("produce", help="run a producer's plan against a service")
    p.add_argument("name", help="a producer of the gate.producers entry-point group")
    p.add_argument("--plan", required=True, help="a plan name or a plan file")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="0 runs inline")
    p.add_argument("--batch-rows", type=int, default=1000)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--retries", type=int, default=5, help="per request, with backoff")
    add_connection_args(p)
    p.set_defaults(handler=produce)
