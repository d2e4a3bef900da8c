"""The image's HEALTHCHECK: GET /healthz of the `gate serve` running as PID 1.

It reads that process's own ``--host``/``--port`` (so a compose file that changes the
command needs no second setting), asks a wildcard address on loopback, and exits 0 only
when the service answers 200 with ``"status": "ok"``. ``GATE_HEALTHCHECK_URL`` overrides
the address. Standard library only: the image has no curl.
"""

from __future__ import annotations

import json
import os
import sys
import urllib.request


def serve_address(argv: list[str]) -> tuple[str, int]:
    host, port = "127.0.0.1", 8000
    for i, arg in enumerate(argv):
        for flag in ("--host", "--port"):
            value = None
            if arg == flag and i + 1 < len(argv):
                value = argv[i + 1]
            elif arg.startswith(flag + "="):
                value = arg.split("=", 1)[1]
            if value is None:
                continue
            if flag == "--host":
                host = value
            else:
                port = int(value)
    if host in ("", "0.0.0.0"):
        host = "127.0.0.1"
    elif host == "::":
        host = "::1"
    return host, port


def main() -> int:
    url = os.environ.get("GATE_HEALTHCHECK_URL")
    if not url:
        with open("/proc/1/cmdline", "rb") as f:
            argv = [a.decode() for a in f.read().split(b"\0") if a]
        host, port = serve_address(argv)
        url = f"http://[{host}]:{port}/healthz" if ":" in host else f"http://{host}:{port}/healthz"
    try:
        with urllib.request.urlopen(url, timeout=4) as response:
            body = json.load(response)
    except Exception as exc:  # any failure is "unhealthy", with the reason in the health log
        print(f"unhealthy: {url}: {exc}", file=sys.stderr)
        return 1
    if body.get("status") != "ok":
        print(f"unhealthy: {url}: {body}", file=sys.stderr)
        return 1
    print(f"ok: {url} at schema revision {body.get('schema_revision')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
