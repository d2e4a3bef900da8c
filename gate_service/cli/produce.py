"""``gate produce``: run a producer's plan against a service (HTTP only).

Exit status: 0 when the plan ran out, or when ``--until-decided FILE`` stopped it
because every claim of the file is final (the items left are not run, and the summary
says why); 2 for a refusal, a lost service or an unknown
producer or plan (via ``main``); 128 + the signal's number when SIGINT (130) or SIGTERM
(143) stopped the run, after the finished items were posted (the shell's convention,
so a script tells an interrupted run from a finished one).
"""

from __future__ import annotations

import argparse
import os

from .connection import add_connection_args, connect
from .errors import CommandError


def produce(args: argparse.Namespace) -> int:
    from producers.deciding import UntilDecided
    from producers.executors import ExecutorUnavailable
    from producers.registry import load_producer
    from producers.runner import register as register_producer
    from producers.runner import run_producer

    # an unknown producer or plan, a refusal or a lost service is exit 2, via main
    with connect(args, retries=args.retries) as client:
        if args.register_only:
            register_producer(client, load_producer(args.name), args.plan)
            print(f"{args.name}: experiments and the entities of plan {args.plan} registered")
            return 0
        until = None
        if args.until_decided is not None:
            from pathlib import Path

            from .check import load_claims

            claims = load_claims(Path(args.until_decided))
            until = UntilDecided(client, claims, args.until_decided)
        try:
            summary = run_producer(
                args.name,
                args.plan,
                client,
                workers=args.workers,
                executor=args.executor,
                ray_address=args.ray_address,
                batch_rows=args.batch_rows,
                progress=not args.quiet,
                until_decided=until,
            )
        except ExecutorUnavailable as unavailable:
            raise CommandError(str(unavailable)) from None
    print(summary.line(), flush=True)
    return 0 if summary.signum is None else 128 + summary.signum


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "produce",
        help="run a producer's plan against a service",
        description="Run a producer's plan against a service. Stored items are skipped "
        "(run again to resume); Ctrl-C or SIGTERM stops cleanly, posting finished items. "
        "A producer token runs plans against experiments an admin registered; registering "
        "a new experiment needs an admin token.",
    )
    p.add_argument("name", help="a producer of the gate.producers entry-point group")
    p.add_argument("--plan", required=True, help="a plan name or a plan file")
    p.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="local processes (0 runs inline); not used by --executor ray",
    )
    p.add_argument(
        "--executor",
        choices=("local", "ray"),
        default="local",
        help="local: a process pool here; ray: items as tasks of a Ray cluster (the ray extra)",
    )
    p.add_argument(
        "--ray-address",
        default=None,
        help="the Ray cluster to join (host:port of its head, or ray://host:10001); "
        "default: $RAY_ADDRESS, else a new local cluster",
    )
    p.add_argument("--batch-rows", type=int, default=1000)
    p.add_argument(
        "--until-decided",
        default=None,
        metavar="FILE",
        help="a claim file: after each posted batch its claims are posted (each evaluation "
        "on new data a look), and the run stops once every one is final "
        "(docs/sequential.md); the items left are not run",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--retries", type=int, default=5, help="per request, with backoff")
    p.add_argument(
        "--register-only",
        action="store_true",
        help="register the producer's experiments and the plan's entities, run nothing "
        "(an admin's step before producer tokens run plans)",
    )
    add_connection_args(p)
    p.set_defaults(handler=produce)
