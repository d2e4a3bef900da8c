"""``gate wait [URL] --timeout S``: wait until a service answers ``/healthz``, with a deadline.

For CI jobs that start ``gate serve`` in the background: exit 0 with one line once the
service is healthy, exit 2 with one line (what was last seen) when the deadline passes.
"""

from __future__ import annotations

import argparse
import re
import time

from producers.client import GateClient, ServiceError, ServiceRefused

from .connection import load_settings
from .errors import CommandError

_GAVE_UP = re.compile(r" \(gave up after \d+ attempts?\)$")


def wait_healthy(url: str, timeout: float, interval: float) -> dict[str, object]:
    """Poll ``GET {url}/healthz`` until it answers ``status: ok``; its body, or CommandError."""
    started = time.monotonic()
    deadline = started + timeout
    last = "no answer yet"
    while True:
        remaining = deadline - time.monotonic()
        try:
            with GateClient(url, retries=0, timeout=max(0.5, min(5.0, remaining))) as client:
                health = client.health()
        except (ServiceError, ServiceRefused) as exc:
            last = _GAVE_UP.sub("", str(exc).removeprefix("health check: "))
        else:
            if health.get("status") == "ok":
                return health
            last = f"/healthz answered status {health.get('status')!r}"
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            raise CommandError(f"{url}: not healthy after {timeout:g} s (last: {last})")
        time.sleep(min(interval, remaining))


def wait(args: argparse.Namespace) -> int:
    if args.timeout <= 0 or args.interval <= 0:
        raise CommandError("--timeout and --interval must be positive numbers of seconds")
    url = args.url if args.url is not None else load_settings().url
    if not url:
        raise CommandError("no service URL: pass URL or set GATE_URL")
    started = time.monotonic()
    health = wait_healthy(url, args.timeout, args.interval)
    print(
        f"gate: {url} is healthy after {time.monotonic() - started:.1f} s "
        f"(gate {health.get('gate_version')}, {health.get('database')} database)"
    )
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    w = sub.add_parser("wait", help="wait until a service is healthy (exit 2 after --timeout)")
    w.add_argument("url", nargs="?", default=None, help="the service (default: $GATE_URL)")
    w.add_argument("--timeout", type=float, default=60.0, help="seconds to wait (default 60)")
    w.add_argument(
        "--interval", type=float, default=1.0, help="seconds between tries (default 1)"
    )
    w.set_defaults(handler=wait)
