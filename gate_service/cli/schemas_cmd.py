"""``gate schemas export DIR``: the JSON Schemas of the wire models."""

from __future__ import annotations

import argparse
from pathlib import Path


def export(args: argparse.Namespace) -> int:
    from schemas.export import export_schemas

    for path in export_schemas(Path(args.directory)):
        print(path)
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    schemas = sub.add_parser("schemas", help="wire-model JSON Schemas")
    actions = schemas.add_subparsers(dest="schemas_command", required=True, metavar="ACTION")
    p = actions.add_parser("export", help="write the JSON Schemas into DIR")
    p.add_argument("directory", metavar="DIR")
    schemas.set_defaults(handler=export)
