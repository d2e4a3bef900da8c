"""``gate token create``: a new API token, printed once."""

from __future__ import annotations

import argparse
import sys

from .connection import load_settings


def create(args: argparse.Namespace) -> int:
    from ..db import tokens
    from ..server import prepare_database

    database = prepare_database(load_settings())
    try:
        with database.session() as session:
            token = tokens.create(session, args.role, args.name)
    finally:
        database.dispose()
    print(token)
    print(f"gate: a {args.role} token; it is shown only once, store it now", file=sys.stderr)
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    token = sub.add_parser("token", help="API tokens")
    actions = token.add_subparsers(dest="token_command", required=True, metavar="ACTION")
    p = actions.add_parser("create", help="create a token and print it once")
    p.add_argument("--role", required=True, choices=["read", "producer", "admin"])
    p.add_argument("--name", default="", help="a label to remember it by")
    token.set_defaults(handler=create)
