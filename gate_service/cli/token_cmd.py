"""``gate token create | list | revoke``: API tokens, on the configured database.

The secret is printed once, by ``create``; ``list`` shows everything else. The admin
routes ``POST /tokens``, ``GET /tokens`` and ``DELETE /tokens/{id}`` do the same over HTTP.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import Any, TypeVar

from .connection import load_settings

T = TypeVar("T")


def _on_database(action: Callable[[Any], T]) -> T:
    from ..server import prepare_database

    database = prepare_database(load_settings())
    try:
        with database.session() as session:
            return action(session)
    finally:
        database.dispose()


def create(args: argparse.Namespace) -> int:
    from ..db import tokens

    created = _on_database(lambda session: tokens.create_token(session, args.role, args.name))
    print(created.token)
    print(
        f"gate: token {created.info.id} ({args.role}); it is shown only once, store it now",
        file=sys.stderr,
    )
    return 0


def list_tokens(args: argparse.Namespace) -> int:
    from ..db import tokens

    found = _on_database(lambda session: tokens.list_tokens(session, include_revoked=args.all))
    header = ["id", "name", "role", "created", "last used"] + (["revoked"] if args.all else [])
    table = [header]
    for info in found:
        line = [
            str(info.id),
            info.name or "-",
            info.role,
            info.created_at,
            info.last_used_at or "never",
        ]
        if args.all:
            line.append(info.revoked_at or "-")
        table.append(line)
    widths = [max(len(line[i]) for line in table) for i in range(len(header))]
    for line in table:
        print(
            "  ".join(cell.ljust(width) for cell, width in zip(line, widths, strict=True)).rstrip()
        )
    if not found:
        print("gate: no tokens: the service runs open on loopback", file=sys.stderr)
    return 0


def revoke(args: argparse.Namespace) -> int:
    from ..db import tokens

    info = _on_database(lambda session: tokens.revoke(session, args.id))
    print(
        f"gate: token {info.id} ({info.role}, {info.name or 'no name'}) revoked at {info.revoked_at}"
    )
    return 0


def open_mode(args: argparse.Namespace) -> int:
    from ..db import tokens
    from .errors import CommandError

    if not args.confirm:
        raise CommandError(
            "open-mode serves anyone who reaches the loopback port without a token: pass "
            "--confirm to return the store to it (every token must be revoked first)"
        )
    released = _on_database(tokens.release_open_mode)
    print(
        f"gate: open mode: {released} revoked token(s) released; requests without a token "
        "are served on loopback until a token is created (revoked tokens stay refused)"
    )
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    token = sub.add_parser("token", help="API tokens (create, list, revoke)")
    actions = token.add_subparsers(dest="token_command", required=True, metavar="ACTION")
    p = actions.add_parser("create", help="create a token and print it once")
    p.add_argument("--role", required=True, choices=["read", "producer", "admin"])
    p.add_argument("--name", default="", help="a label to remember it by")
    p.set_defaults(handler=create)
    p = actions.add_parser("list", help="id, name, role, created, last used (never the secret)")
    p.add_argument("--all", action="store_true", help="include revoked tokens")
    p.set_defaults(handler=list_tokens)
    p = actions.add_parser("revoke", help="revoke a token by its id; refused from then on")
    p.add_argument("id", type=int, help="the id `gate token list` shows")
    p.set_defaults(handler=revoke)
    p = actions.add_parser(
        "open-mode",
        help="return the store to open mode (no token), once every token is revoked",
    )
    p.add_argument("--confirm", action="store_true", help="yes, serve without tokens")
    p.set_defaults(handler=open_mode)
