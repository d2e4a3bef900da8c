"""The ``gate`` command line (DESIGN §11).

One module per group of commands, each with ``register(subparsers)``. ``main`` turns
every user-facing failure into one line ``gate: error: ...`` on stderr and exit
status 2 (``gate check`` also exits 1 when a verdict differs from its expectation);
a traceback means a bug in the gate, not a mistake of the user.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from pydantic import ValidationError
from sqlalchemy.engine import make_url
from sqlalchemy.exc import ArgumentError, SQLAlchemyError

from gate_client import RowError
from producers.base import UnknownPlan
from producers.client import ServiceError, ServiceRefused
from producers.registry import UnknownProducer
from schemas.messages import plain_message

from .. import __version__
from ..errors import GateError
from . import (
    check,
    db_cmd,
    demo,
    experiment_cmd,
    import_csv,
    plan_cmd,
    produce,
    report,
    schemas_cmd,
    serve,
    token_cmd,
    wait,
)
from .errors import EXIT_ERROR, CommandError

__all__ = ["EXIT_ERROR", "CommandError", "build_parser", "main"]

#: Top-level modules of the ``sim`` extra; a missing one is an installation step, not a bug.
SIM_MODULES = frozenset({"mujoco", "mujoco_mjx", "mjx", "jax", "jaxlib", "optax", "mujoco_menagerie"})
SIM_INSTALL = "pip install -e '.[sim]' (or pip install 'cross-embodiment-gate[sim]')"

COMMANDS = (
    serve, db_cmd, token_cmd, schemas_cmd, produce, experiment_cmd, import_csv, check, plan_cmd,
    wait, demo, report,
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gate", description="The gate: certify or refute cross-embodiment claims."
    )
    parser.add_argument("--version", action="version", version=f"gate {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.register(sub)
    return parser


def _database_label() -> str:
    """The configured database URL, password hidden, for a database error's line."""
    from .connection import load_settings

    try:
        url = load_settings().database_url
        return make_url(url).render_as_string(hide_password=True)
    except (CommandError, ArgumentError):
        return "the configured database"


def _os_error(exc: OSError) -> str:
    if exc.filename is not None and exc.strerror:
        return f"{exc.filename}: {exc.strerror}"
    return str(exc)


def _validation_error(exc: ValidationError) -> str:
    first = exc.errors()[0]
    where = ".".join(str(p) for p in first["loc"])
    more = f" (and {exc.error_count() - 1} more)" if exc.error_count() > 1 else ""
    message = plain_message(dict(first))
    return f"{exc.title}: {where + ': ' if where else ''}{message}{more}"


def _error_line(exc: BaseException) -> str | None:
    """The one line for a user-facing failure; None for anything else (a bug)."""
    if isinstance(exc, CommandError):
        return exc.message
    if isinstance(exc, GateError):
        return str(exc.detail)
    if isinstance(exc, (UnknownProducer, UnknownPlan, ServiceError, ServiceRefused, RowError)):
        return str(exc).strip("'\"")
    if isinstance(exc, SQLAlchemyError):
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return f"database {_database_label()}: {first}"
    if isinstance(exc, ModuleNotFoundError):
        missing = (exc.name or "").split(".")[0]
        if missing not in SIM_MODULES:
            return None
        return (
            f"the embodiment producer needs the sim extra (missing module {missing!r}): "
            f"install it with {SIM_INSTALL}"
        )
    if isinstance(exc, OSError):
        return _os_error(exc)
    if isinstance(exc, ValidationError):
        return _validation_error(exc)
    return None


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        status: int = args.handler(args)
        return status
    except KeyboardInterrupt:
        return 130
    except Exception as exc:
        message = _error_line(exc)
        if message is None:
            raise
        print(f"gate: error: {' '.join(message.splitlines())}", file=sys.stderr)
        return exc.status if isinstance(exc, CommandError) else EXIT_ERROR
