"""``gate db upgrade``: migrate the configured database."""

from __future__ import annotations

import argparse

from .connection import load_settings


def upgrade(_args: argparse.Namespace) -> int:
    from ..db.engine import Database
    from ..db.migrate import current_revision
    from ..db.migrate import upgrade as migrate

    database = Database(load_settings().database_url)
    try:
        migrate(database.engine)
        print(f"database at revision {current_revision(database.engine)}")
    finally:
        database.dispose()
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    db = sub.add_parser("db", help="database schema")
    actions = db.add_subparsers(dest="db_command", required=True, metavar="ACTION")
    actions.add_parser("upgrade", help="migrate the configured database to the newest schema")
    db.set_defaults(handler=upgrade)
