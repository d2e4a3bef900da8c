"""``gate experiment register FILE``: register an experiment spec (YAML or JSON) over HTTP."""

from __future__ import annotations

import argparse

from gate_client import Gate
from gate_client.gate import read_spec_file
from schemas import ExperimentSpec

from .connection import add_connection_args, connect


def load_spec(path: str) -> ExperimentSpec:
    """The experiment spec in ``path``; a bad field is one line naming it (via main)."""
    return ExperimentSpec.model_validate(read_spec_file(path))


def register_file(gate: Gate, path: str) -> str:
    """Register the spec in ``path``; the line saying what happened."""
    info, created = gate.register_reporting(load_spec(path))
    what = "registered" if created else "already registered (the same spec)"
    return (
        f"experiment {info.spec.name}: {what}, {info.n_rows} rows on {info.n_units} units "
        f"(unit keys {list(info.spec.unit_keys)})"
    )


def _register(args: argparse.Namespace) -> int:
    with connect(args) as client:
        gate = Gate(client)
        print(register_file(gate, args.file))
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("experiment", help="register an experiment (its units, measures, roles)")
    actions = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    r = actions.add_parser(
        "register",
        help="register the experiment spec in FILE (YAML or JSON); the same spec again is "
        "a no-op, another spec under its name is refused",
    )
    r.add_argument("file", help="the spec: name, unit_keys, replicate_key, measures, ...")
    add_connection_args(r)
    r.set_defaults(handler=_register)
