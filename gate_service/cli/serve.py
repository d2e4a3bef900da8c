"""``gate serve``: run the service on the configured database."""

from __future__ import annotations

import argparse
import sys

from .connection import load_settings
from .errors import CommandError


def serve(args: argparse.Namespace) -> int:
    import uvicorn

    from ..api.app import create_app
    from ..server import check_binding, listening_socket, prepare_database, socket_url

    settings = load_settings()
    database = prepare_database(settings)
    open_mode = check_binding(database, args.host)
    if open_mode:
        print(
            "gate: open mode: no API token exists, so every route is open and the service "
            f"listens on loopback only ({args.host}); create one with "
            "`gate token create --role admin`",
            file=sys.stderr,
        )
    try:
        sock = listening_socket(args.host, args.port)
    except OSError as exc:
        database.dispose()
        raise CommandError(f"cannot listen on {args.host}:{args.port}: {exc.strerror or exc}") from exc
    # the one line a parent process waits for (port 0 is resolved to the real port here)
    print(f"gate: listening on {socket_url(sock)}", file=sys.stderr, flush=True)
    config = uvicorn.Config(
        create_app(settings, database),
        host=args.host,
        port=sock.getsockname()[1],
        log_level=args.log_level,
    )
    try:
        uvicorn.Server(config).run(sockets=[sock])
    finally:
        sock.close()
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("serve", help="run the service (database from GATE_DATABASE_URL)")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8000, help="0 picks a free port")
    p.add_argument("--log-level", default="info")
    p.set_defaults(handler=serve)
