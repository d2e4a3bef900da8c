"""The ``gate`` command line (DESIGN §11). Every error ends in one clear line and a non-zero exit."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from sqlalchemy.exc import SQLAlchemyError

from . import __version__
from .cli_client import ClientCommandError
from .errors import GateError
from .settings import get_settings

EXIT_ERROR = 2


class CliError(Exception):
    """A user-facing failure: printed as one line, exit status 2 unless given."""

    def __init__(self, message: str, status: int = EXIT_ERROR) -> None:
        super().__init__(message)
        self.status = status


def _serve(args: argparse.Namespace) -> int:
    import uvicorn

    from .api.app import create_app
    from .server import check_binding, prepare_database

    settings = get_settings()
    database = prepare_database(settings)
    open_mode = check_binding(database, args.host)
    if open_mode:
        print(
            "gate: open mode: no API token exists, so every route is open and the service "
            f"listens on loopback only ({args.host}); create one with "
            "`gate token create --role admin`",
            file=sys.stderr,
        )
    uvicorn.run(
        create_app(settings, database),
        host=args.host,
        port=args.port,
        log_level=args.log_level,
    )
    return 0


def _db_upgrade(_args: argparse.Namespace) -> int:
    from .db.engine import Database
    from .db.migrate import current_revision, upgrade

    database = Database(get_settings().database_url)
    upgrade(database.engine)
    print(f"database at revision {current_revision(database.engine)}")
    return 0


def _token_create(args: argparse.Namespace) -> int:
    from .db import tokens
    from .server import prepare_database

    database = prepare_database(get_settings())
    with database.session() as session:
        token = tokens.create(session, args.role, args.name)
    print(token)
    print(f"gate: a {args.role} token; it is shown only once, store it now", file=sys.stderr)
    return 0


def _schemas_export(args: argparse.Namespace) -> int:
    from schemas.export import export_schemas

    for path in export_schemas(Path(args.directory)):
        print(path)
    return 0


def _demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    return run_demo(data=args.data)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gate", description="The gate: certify or refute cross-embodiment claims."
    )
    parser.add_argument("--version", action="version", version=f"gate {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    serve = sub.add_parser("serve", help="run the service (database from GATE_DATABASE_URL)")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8000)
    serve.add_argument("--log-level", default="info")
    serve.set_defaults(handler=_serve)

    db = sub.add_parser("db", help="database schema")
    db_sub = db.add_subparsers(dest="db_command", required=True, metavar="ACTION")
    db_sub.add_parser("upgrade", help="migrate the configured database to the newest schema")
    db.set_defaults(handler=_db_upgrade)

    token = sub.add_parser("token", help="API tokens")
    token_sub = token.add_subparsers(dest="token_command", required=True, metavar="ACTION")
    create = token_sub.add_parser("create", help="create a token and print it once")
    create.add_argument("--role", required=True, choices=["read", "producer", "admin"])
    create.add_argument("--name", default="", help="a label to remember it by")
    token.set_defaults(handler=_token_create)

    schemas_cmd = sub.add_parser("schemas", help="wire-model JSON Schemas")
    schemas_sub = schemas_cmd.add_subparsers(
        dest="schemas_command", required=True, metavar="ACTION"
    )
    export = schemas_sub.add_parser("export", help="write the JSON Schemas into DIR")
    export.add_argument("directory", metavar="DIR")
    schemas_cmd.set_defaults(handler=_schemas_export)

    demo = sub.add_parser("demo", help="the main job on the embedded default (SQLite, local)")
    demo.add_argument("--data", default=None, help="a folder of committed result CSVs")
    demo.set_defaults(handler=_demo)

    from .cli_client import register_commands

    register_commands(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        status: int = args.handler(args)
        return status
    except ClientCommandError as exc:
        print(f"gate: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except CliError as exc:
        print(f"gate: error: {exc}", file=sys.stderr)
        return exc.status
    except GateError as exc:
        print(f"gate: error: {exc.detail}", file=sys.stderr)
        return EXIT_ERROR
    except SQLAlchemyError as exc:
        first = str(exc).splitlines()[0]
        url = os.environ.get("GATE_DATABASE_URL", "the default SQLite file")
        print(f"gate: error: database {url}: {first}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
