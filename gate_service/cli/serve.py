"""``gate serve``: run the service on the configured database."""

from __future__ import annotations

import argparse
import os
import socket
import sys
from typing import Any

from sqlalchemy.engine import make_url

from .connection import load_settings
from .errors import CommandError

#: The app factory each worker process of ``--workers N`` imports and calls.
APP_FACTORY = "gate_service.cli.serve:worker_app"


def worker_app() -> Any:
    """A worker process's app: the collector tuned as in a single-process ``gate serve``
    (`gate_service.server.tune_gc`), then `create_app` from the environment."""
    from ..api.app import create_app
    from ..server import tune_gc

    tune_gc()
    return create_app()


def _check_workers(workers: int, database_url: str) -> None:
    if workers < 1:
        raise CommandError(f"--workers: must be at least 1, got {workers}")
    if workers > 1 and make_url(database_url).get_backend_name() == "sqlite":
        raise CommandError(
            f"--workers {workers} needs PostgreSQL: SQLite lets one process write at a time, "
            "so more server processes would only queue on its lock; run one worker, or set "
            "GATE_DATABASE_URL=postgresql://..."
        )


def _start(args: argparse.Namespace) -> tuple[Any, socket.socket, bool]:
    """Migrate or check the database, check the binding and listen: (database, socket,
    open mode). Raises before anything serves."""
    from ..server import check_binding, listening_socket, prepare_database

    settings = load_settings()
    _check_workers(args.workers, settings.database_url)
    if args.start_workers and args.workers != 1:
        raise CommandError(
            f"--start-workers: with --workers {args.workers} each server process starts its "
            "own evaluation workers on its first claim; use --start-workers with --workers 1"
        )
    database = prepare_database(settings)
    try:
        open_mode = check_binding(database, args.host)
        try:
            sock = listening_socket(args.host, args.port)
        except OSError as exc:
            raise CommandError(
                f"cannot listen on {args.host}:{args.port}: {exc.strerror or exc}"
            ) from exc
    except BaseException:
        database.dispose()
        raise
    return database, sock, open_mode


def serve(args: argparse.Namespace) -> int:
    import uvicorn

    from ..api.app import create_app
    from ..api.security import server_log_config
    from ..server import (
        discard_sqlite_file,
        new_sqlite_file,
        socket_url,
        start_evaluation_workers,
        tune_gc,
    )

    created = new_sqlite_file(load_settings().database_url)
    try:
        database, sock, open_mode = _start(args)
    except BaseException:
        if created is not None:  # a refused start leaves no file behind
            discard_sqlite_file(created)
        raise
    if open_mode:
        print(
            "gate: open mode: no API token exists, so every route is open and the service "
            f"listens on loopback only ({args.host}); create one with "
            "`gate token create --role admin`",
            file=sys.stderr,
        )
    # the one line a parent process waits for (port 0 is resolved to the real port here)
    print(f"gate: listening on {socket_url(sock)}", file=sys.stderr, flush=True)
    port = sock.getsockname()[1]
    try:
        if args.workers == 1:
            settings = load_settings().model_copy(update={"bind_host": args.host})
            config = uvicorn.Config(
                create_app(settings, database),
                host=args.host,
                port=port,
                log_level=args.log_level,
                log_config=server_log_config(),
            )
            if args.start_workers:  # before the first claim, not on its clock
                start_evaluation_workers(settings)
            tune_gc()
            uvicorn.Server(config).run(sockets=[sock])
        else:
            database.dispose()  # each worker opens its own pool
            _run_workers(args, sock, port)
    finally:
        sock.close()
        database.dispose()
    return 0


def _run_workers(args: argparse.Namespace, sock: socket.socket, port: int) -> None:
    """N uvicorn worker processes on the one listening socket, each with its own app and
    its share of the database connections (``Settings.connections_per_worker``)."""
    import uvicorn
    from uvicorn.supervisors import Multiprocess

    from ..api.security import server_log_config

    # The workers build their settings from the environment, as `create_app()` does.
    os.environ["GATE_WORKERS"] = str(args.workers)
    os.environ["GATE_BIND_HOST"] = args.host
    config = uvicorn.Config(
        APP_FACTORY,
        factory=True,
        host=args.host,
        port=port,
        workers=args.workers,
        log_level=args.log_level,
        log_config=server_log_config(),
    )
    Multiprocess(config, sockets=[sock]).run()


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("serve", help="run the service (database from GATE_DATABASE_URL)")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8000, help="0 picks a free port")
    p.add_argument("--log-level", default="info")
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        help="server processes (PostgreSQL only; they share GATE_DB_MAX_CONNECTIONS)",
    )
    p.add_argument(
        "--start-workers",
        action="store_true",
        help="start the claim evaluation workers now rather than on the first claim "
        "(a persistent server: the first claims do not wait for the workers' imports; "
        "with --workers 1 only)",
    )
    p.set_defaults(handler=serve)
