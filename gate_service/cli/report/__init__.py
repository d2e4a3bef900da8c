"""``gate report``: the paper's numbers beside ours, as Markdown (``docs/reproduction.md``).

The paper's values live in ``gate_service/cli/claims/paper_values.yaml`` (shipped in the
package, as ``paper.yaml`` is; read by `.values`): for each entry its section, the paper's value, where ours
comes from, the rule that decides "agree", and why a difference is known or likely.
``gate report`` posts every claim of the claim file (``paper.yaml`` by default) to a
service (``--url``) or to a temporary embedded one loaded with the committed CSVs
(``--data DIR``, with `demo.load_data`), reads the unit tables it needs, computes each
entry, and writes one Markdown table per table and section of the paper, then every
claim's verdict. The output holds no time, path or version that changes run to run: the
same data give the same file, byte for byte.

Where ours comes from (an entry's ``ours``, `.sources`):

- ``claim`` + ``field``: a field of that claim's verdict: ``estimate`` (with ``ci`` and
  ``n_units``), ``metric``, ``baseline`` (a baseline's value), ``gap`` (the claim minus a
  baseline, with its interval), ``test`` (a value under ``tests`` at ``path``; ``ci_path``
  and ``n_path`` optional), ``list`` (the median of, or count above a threshold of, one
  key over a list under ``tests``), ``mean_of`` (the mean of a key over such a list),
  ``verdict`` (the verdict alone: a refusal shows as ``refused``), ``n_units``.
- ``claims`` + ``field``: several claims at once: ``max_abs_estimate`` (with how many
  intervals contain 0), ``max_estimate``, ``ci_width_ratio`` (the first's interval width
  over the second's), ``metric_range`` (the mean of their metrics, with the range: e.g.
  one claim per random-forest seed).
- ``compute``: a descriptive computation on an experiment's unit table (`.values.COMPUTATIONS`):
  ``mean``, ``median``, ``se``, ``fraction_above``, ``count_above``, ``level_difference``
  (per group of ``by``, the mean at ``levels[0]`` minus the mean at ``levels[1]`` of
  ``factor``; then their mean, or with ``statistic: positive`` how many are positive),
  ``mean_spearman`` (per group, Spearman of ``x`` and the measure; then their mean);
  ``loo_fit`` (Spearman of the measure against a model's plain leave-one-unit-out
  predictions from one indicator, ``feature`` == ``equals``: the class bit without the
  gate's orientation rule); ``replicate_difference`` reads the stored rows instead, per replicate (seed), as does any
  computation with ``rows: true`` (e.g. a mean at one seed, ``where: {replicate: 0}``).
- ``not_run``: a stated reason (e.g. section 4.5, which is issue 14).

Whether ours agrees with the paper's is `.agree.agreement` under the entry's own rule and
the report's (one verdict, no opposite signs, the paper's excluded null excluded, a fail
only with its positive control); the Markdown is `.markdown.build_report`, which gives a
number one status wherever it appears and labels trivial agreements.
"""

from __future__ import annotations

import argparse
import contextlib
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from producers.client import GateClient, ServiceRefused

from ..check import (
    REFUSED_STATUS,
    claim_timeout,
    judged,
    load_claims,
    post_claim,
    posting_order,
    refusal_text,
)
from ..connection import add_connection_args, connect
from ..errors import CommandError
from .agree import agreement
from .markdown import build_report
from .sources import Evidence, Ours
from .values import Section, load_values

__all__ = [
    "VALUES_FILE",
    "Evidence",
    "Ours",
    "agreement",
    "build_report",
    "gather",
    "load_values",
    "register",
]

CLAIMS_FILE = Path(__file__).resolve().parent.parent / "claims" / "paper.yaml"
VALUES_FILE = Path(__file__).resolve().parent.parent / "claims" / "paper_values.yaml"
DEFAULT_OUT = Path("docs") / "reproduction.md"


def gather(
    client: GateClient,
    claims: Sequence[Mapping[str, Any]],
    sections: Sequence[Section],
    log: Callable[[str], None] = print,
) -> Evidence:
    """Post every claim, read the unit tables (and rows) the entries use."""
    experiments = {str(c["experiment"]) for c in claims}
    row_experiments = set()
    for section in sections:
        for entry in section.entries:
            if "compute" in entry.ours:
                experiments.add(str(entry.ours["experiment"]))
                if entry.ours["compute"] == "replicate_difference" or entry.ours.get("rows"):
                    row_experiments.add(str(entry.ours["experiment"]))
    units: dict[str, list[Mapping[str, Any]]] = {}
    for name in sorted(experiments):
        try:
            units[name] = list(client.units(name)["units"])
        except ServiceRefused as exc:
            if exc.status != 404:
                raise
            units[name] = []
    rows = {name: _rows(client, name) for name in sorted(row_experiments) if units.get(name)}
    answers: dict[str, Mapping[str, Any]] = {}
    # as gate check waits: the server's limit, and a claim without an answer is looked up,
    # never posted twice (a retried POST of a claim still being evaluated is a 409)
    health = client.health()
    timeout, wait_s = claim_timeout(health, None), claim_timeout(health, None)
    for claim in posting_order(claims):
        name = str(claim["name"])
        if not units.get(str(claim["experiment"])):
            answers[name] = {"not_run": True}
            log(f"gate report: {name}: not run (no rows of {claim['experiment']})")
            continue
        try:
            answers[name] = post_claim(client, dict(claim), timeout, wait_s)
        except ServiceRefused as exc:
            if exc.status != REFUSED_STATUS:
                raise
            answers[name] = {"refused": refusal_text(exc.detail)}
        answer = answers[name]
        log(f"gate report: {name}: {'refused' if 'refused' in answer else judged(answer)}")
    return Evidence({str(c["name"]): c for c in claims}, answers, units, rows)


def _rows(client: GateClient, experiment: str) -> list[Mapping[str, Any]]:
    out: list[Mapping[str, Any]] = []
    after = 0
    while True:
        page = client.get(
            f"/experiments/{experiment}/results",
            f"reading rows of {experiment}",
            params={"after": after, "limit": 1000},
        )
        out += page["rows"]
        if page.get("next_after") is None:
            return out
        after = page["next_after"]


@contextlib.contextmanager
def embedded_service(data: Path) -> Iterator[GateClient]:
    """A temporary SQLite service loaded with the CSVs of ``data`` (`demo.load_data`)."""
    from ...server import BackgroundServer, prepare_database
    from ...settings import Settings
    from ..demo import load_data

    if not data.is_dir():
        raise CommandError(f"--data {data}: no such directory")
    with tempfile.TemporaryDirectory(prefix="gate-report-") as tmp:
        settings = Settings(database_url=f"sqlite:///{Path(tmp) / 'gate.db'}")
        database = prepare_database(settings, migrate=True)
        try:
            with BackgroundServer(settings, database) as server, GateClient(server.url) as client:
                load_data(client, data)
                yield client
        finally:
            database.dispose()


def run_report(args: argparse.Namespace) -> int:
    claims = load_claims(Path(args.claims) if args.claims else CLAIMS_FILE)
    sections = load_values(Path(args.values) if args.values else VALUES_FILE)
    out = Path(args.out)
    if not out.parent.is_dir():
        raise CommandError(f"--out {out}: no such directory {out.parent}")
    if args.data is not None:
        if args.url is not None:
            raise CommandError("--url and --data exclude each other")
        with embedded_service(Path(args.data)) as client:
            evidence = gather(client, claims, sections)
        source = "a temporary embedded service loaded with the committed CSVs (`--data`)"
    else:
        with connect(args) as client:
            client.health()
            evidence = gather(client, claims, sections)
        source = "a running service (`--url`)"
    text = build_report(sections, evidence, source=source)
    try:
        out.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise CommandError(f"--out {out}: {exc.strerror or exc}") from exc
    print(f"gate report: wrote {out}")
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("report", help="write the paper's numbers beside ours (Markdown)")
    p.add_argument(
        "--data",
        default=None,
        metavar="DIR",
        help="load these committed CSVs into a temporary embedded service instead of --url",
    )
    p.add_argument(
        "--out",
        default=str(DEFAULT_OUT),
        metavar="FILE",
        help=f"where to write the report (default {DEFAULT_OUT})",
    )
    p.add_argument(
        "--claims",
        default=None,
        metavar="FILE",
        help="a claim file (default: the paper's claims, shipped with the package)",
    )
    p.add_argument(
        "--values",
        default=None,
        metavar="FILE",
        help="the paper's values (default: paper_values.yaml, shipped with the package)",
    )
    add_connection_args(p)
    p.set_defaults(handler=run_report)
