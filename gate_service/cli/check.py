"""``gate check``: post every claim of a file, print one line each, set the exit code.

Exit status: 0 when every verdict equals its ``expect`` (or passes where none is
given), 1 when one does not, 2 when the file, the connection, a claim or an output
path is invalid, 3 when none differs but at least one is ``interim`` (its plan or its
sequential boundary is not reached yet: it neither passes nor fails, so it is neither
as expected nor not; run the check again when more data are in). A claim that
expects ``interim`` is judged like any other verdict. Exit 1 wins over 3. A claim in
a family is judged by its family-adjusted verdict.

A claim the service stores as a new version is followed by the fields that changed
from its previous version (``version 2 (was 1): expect: "pass" → "fail"``, `spec_diff`).
A fail or an inconclusive is followed by its explanation, indented (the reason, and for
an underpowered fail "not shown (underpowered: MDE ...)", see `check_report`).

``expect: refused`` says the service must refuse the claim (a guard, such as a diversity
contrast without volume control): its 422 counts as expected and the refusal's reason is
printed under its line; a verdict instead is a mismatch (exit 1). Any other refused
claim is still exit 2.
``--junit FILE`` and ``--markdown FILE`` write reports; the Markdown (a table for a PR
comment) is also appended to ``$GITHUB_STEP_SUMMARY`` when that variable is set (GitHub
Actions' own variable, read from the environment, not a ``GATE_*`` setting). Every
output path is checked before any claim is posted, so a bad path costs no claim version.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import textwrap
import time
import traceback
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

import httpx
from pydantic import TypeAdapter, ValidationError

from producers.client import GateClient, ServiceError, ServiceNoAnswer, ServiceRefused
from schemas import ClaimSpec
from schemas.messages import plain_message

from . import check_compare
from .check_report import Outcome, explained_lines, judged, markdown, write_junit
from .claim_file import read_claim_file, where_problem
from .connection import add_connection_args, connect, load_settings
from .errors import CommandError
from .spec_diff import spec_diff

__all__ = ["check", "judged", "line", "load_claims", "posting_order", "register"]

CLAIMS: TypeAdapter[ClaimSpec] = TypeAdapter(ClaimSpec)
#: What gate check raises for a bad file, claim, path or service: ``main`` gives each its
#: one line and exit 2. Anything else is a bug (see `check`).
USER_FACING = (CommandError, ServiceError, ServiceRefused, OSError, ValidationError)
EXIT_OK, EXIT_MISMATCH, EXIT_INVALID, EXIT_INTERIM = 0, 1, 2, 3
_Claim = TypeVar("_Claim", bound=Mapping[str, Any])


def undecided(verdict: dict[str, Any], claim: dict[str, Any]) -> bool:
    """An interim verdict of a claim that expects a decision: not judged yet (exit 3)."""
    return judged(verdict) == "interim" and (claim.get("expect") or "pass") != "interim"


def load_claims(path: Path) -> list[dict[str, Any]]:
    """Claims from YAML or JSON: ``{claims: [...], defaults: {...}}`` or a bare list.

    The file is read by `claim_file.read_claim_file` (UTF-8, bounded depth, no YAML
    aliases) and every ``where`` is bounded (`claim_file.where_problem`); any refusal is
    one `CommandError` line (exit 2) before anything is posted.
    """
    data = read_claim_file(path)
    defaults: dict[str, Any] = {}
    if isinstance(data, dict):
        defaults = data.get("defaults") or {}
        unknown = sorted(set(data) - {"claims", "defaults"})
        if unknown:
            raise CommandError(f"{path}: unknown top-level fields {unknown}")
        data = data.get("claims")
    if not isinstance(data, list) or not data or not isinstance(defaults, dict):
        raise CommandError(f"{path}: expected a non-empty list under 'claims'")
    claims = []
    for index, entry in enumerate(data):
        if not isinstance(entry, dict):
            raise CommandError(f"{path}: claims[{index}] is not a mapping")
        merged = {**defaults, **entry}
        problem = where_problem(merged.get("where"))
        if problem is not None:
            name = entry.get("name", f"claims[{index}]")
            raise CommandError(f"{path}: claim {name}: where: {problem}")
        try:
            CLAIMS.validate_python(merged)
        except ValidationError as exc:
            first = exc.errors()[0]
            where = ".".join(str(p) for p in first["loc"])
            name = entry.get("name", f"claims[{index}]")
            message = plain_message(dict(first))
            raise CommandError(f"{path}: claim {name}: {where}: {message}") from exc
        claims.append(merged)
    names = [c["name"] for c in claims]
    if len(set(names)) != len(names):
        raise CommandError(
            f"{path}: claim names repeat: {sorted(n for n in set(names) if names.count(n) > 1)}"
        )
    return claims


def posting_order(claims: Sequence[_Claim]) -> list[_Claim]:
    """The claims in file order, except that a positive control of the file (``requires:
    [{control: NAME}]``) is posted before the first claim that names it, so that claim's
    verdict is served with its control's verdict on the same data."""
    by_name = {str(c["name"]): c for c in claims}
    order: list[_Claim] = []
    seen: set[str] = set()

    def visit(claim: _Claim) -> None:
        if claim["name"] in seen:
            return
        seen.add(str(claim["name"]))
        for requirement in claim.get("requires") or ():
            if isinstance(requirement, dict) and requirement.get("control") in by_name:
                visit(by_name[requirement["control"]])
        order.append(claim)

    for claim in claims:
        visit(claim)
    return order


def _fmt(value: float | None) -> str:
    return "—" if value is None else f"{value:+.3f}"


def _mde(verdict: dict[str, Any]) -> str:
    """The minimum detectable effect of the claim's design (``power.mde``), or —."""
    mde = (verdict.get("power") or {}).get("mde")
    return "—" if mde is None else f"{mde:.3f}"


def line(verdict: dict[str, Any], ok: bool | None, *, waiting: bool = False) -> str:
    """One claim's line; ``ok`` None when no expectation is being checked; ``waiting``
    for an interim verdict of a claim that expects a decision (``wait``)."""
    ci = verdict.get("ci")
    interval = f"[{ci[0]:+.3f}, {ci[1]:+.3f}]" if ci else "—"
    expect = verdict.get("expect") or "pass"
    mark = "wait" if waiting else "    " if ok is None else "ok  " if ok else "FAIL"
    return (
        f"{mark} {verdict['claim']:<36} {judged(verdict):<12} "
        f"est {_fmt(verdict.get('estimate')):>7} CI {interval:<18} mde {_mde(verdict):>5} "
        f"vs {verdict.get('strongest_baseline') or '—':<13}"
        + ("" if ok is None else f" expect {expect}")
    )


#: The status of a refused claim spec (`ClaimRefused`); others (401, 404, 409) stay exit 2.
REFUSED_STATUS = 422


def refusal_text(detail: Any) -> str:
    """The service's reason for a refusal, as one line (a string, or JSON of anything else)."""
    if isinstance(detail, str):
        return detail
    return json.dumps(detail, ensure_ascii=False, sort_keys=True)


def refused_line(claim: dict[str, Any]) -> str:
    """The line of a claim refused as its file expected."""
    return f"ok   {claim['name']:<36} {'refused':<12} (422, no verdict) expect refused"


def wrapped(text: str) -> list[str]:
    return textwrap.wrap(text, width=100, initial_indent="     ", subsequent_indent="     ")


#: GitHub Actions' step summary file (its own variable, not a GATE_* setting).
STEP_SUMMARY = "GITHUB_STEP_SUMMARY"


def writable(path: Path, option: str) -> None:
    """Refuse an output path that cannot be written, before any claim is posted."""
    parent = path.parent
    if path.is_dir():
        raise CommandError(f"{option} {path}: is a directory")
    if not parent.is_dir():
        raise CommandError(f"{option} {path}: no such directory {parent}")
    target = path if path.exists() else parent
    if not os.access(target, os.W_OK):
        raise CommandError(f"{option} {path}: permission denied")


def _write(path: Path, option: str, text: str, *, append: bool = False) -> None:
    try:
        with path.open("a" if append else "w", encoding="utf-8") as out:
            out.write(text)
    except OSError as exc:
        raise CommandError(f"{option} {path}: {exc.strerror or exc}") from exc


def _same_file(a: Path, b: Path) -> bool:
    return a.resolve() == b.resolve()


def check(args: argparse.Namespace) -> int:
    """`_check`, whose own failures are never exit 1 (1 means a verdict differs).

    A `USER_FACING` failure (a bad file, a refused claim, a lost service) goes on to
    ``main`` as usual, which prints its one line; anything else is a bug in the gate: its traceback is printed and
    it becomes one error line with exit 2, so a CI job never reads it as a verdict.
    """
    try:
        return _check(args)
    except USER_FACING:
        raise
    except Exception as exc:
        traceback.print_exc()
        raise CommandError(
            f"internal error in gate check ({type(exc).__name__}: {exc}); this is a bug in "
            "the gate, not a verdict: please report it with the traceback above"
        ) from exc


#: Seconds a claim's answer may take beyond the server's claim time limit (the read, the
#: store, the network).
CLAIM_TIMEOUT_MARGIN_S = 30.0
#: The wait when /healthz states no limit (an older service).
DEFAULT_CLAIM_TIMEOUT_S = 330.0
#: How often a claim that got no answer is looked up.
LOOKUP_INTERVAL_S = 1.0


def claim_timeout(health: dict[str, Any], given: float | None) -> float:
    """How long to wait for one claim: ``--timeout``, else the server's claim time limit
    (``/healthz`` states it) plus `CLAIM_TIMEOUT_MARGIN_S`."""
    if given is not None:
        return given
    limit = health.get("claim_time_limit_s")
    if isinstance(limit, int | float) and not isinstance(limit, bool) and limit > 0:
        return float(limit) + CLAIM_TIMEOUT_MARGIN_S
    return DEFAULT_CLAIM_TIMEOUT_S


def _normal(spec: Mapping[str, Any]) -> dict[str, Any]:
    """A spec as the service stores and compares it: validated, defaults filled in."""
    normal: dict[str, Any] = CLAIMS.validate_python(spec).model_dump(
        mode="json", exclude={"preregister"}
    )
    return normal


def _same_spec(a: dict[str, Any], b: dict[str, Any]) -> bool:
    return _normal(a) == _normal(b)


def latest_spec(client: GateClient, name: str) -> tuple[int, dict[str, Any]] | None:
    """The claim's latest stored version and its spec, or None when it is not registered."""
    try:
        info = client.get(f"/claims/{name}", f"looking up claim {name}")
    except ServiceRefused as exc:
        if exc.status != 404:
            raise
        return None
    version = info.get("version") if isinstance(info, Mapping) else None
    spec = info.get("spec") if isinstance(info, Mapping) else None
    if not isinstance(version, int) or isinstance(version, bool) or not isinstance(spec, dict):
        return None  # not a claim's record: no diff to show (the post then says what is wrong)
    return version, _normal(spec)


def bump_lines(
    previous: tuple[int, dict[str, Any]] | None, claim: dict[str, Any], answer: Mapping[str, Any]
) -> list[str]:
    """Under a claim the service stored as a new version: which fields made it new."""
    version = answer.get("claim_version")
    if previous is None or not isinstance(version, int) or version <= previous[0]:
        return []
    changes = spec_diff(previous[1], _normal(claim)) or ["no field differs from the file"]
    return wrapped(f"version {version} (was {previous[0]}): " + "; ".join(changes))


def stored_verdict(
    client: GateClient, claim: dict[str, Any], deadline: float
) -> dict[str, Any] | None:
    """The verdict the service stored for exactly this claim spec on the current data,
    looked up (never re-posted) until ``deadline`` (time.monotonic), or None."""
    name = claim["name"]
    while True:
        try:
            info = client.get(f"/claims/{name}", f"looking up claim {name}")
        except ServiceRefused as exc:
            if exc.status != 404:
                raise
            info = None
        if info is not None and _same_spec(info["spec"], claim):
            history = client.get(f"/claims/{name}/verdicts", f"looking up verdicts of {name}")
            for verdict in history:
                if verdict.get("claim_version") == info["version"] and not verdict.get("stale"):
                    return dict(verdict)
        if time.monotonic() >= deadline:
            return None
        time.sleep(LOOKUP_INTERVAL_S)


#: Fields every answer to POST /claims has (a Verdict or a Registration).
ANSWER_FIELDS = ("claim", "claim_version")


def _answer(claim: dict[str, Any], answer: Any) -> dict[str, Any]:
    """The service's answer to a claim, or one error line when it is no Verdict or
    Registration (a 200 from something else at ``--url``)."""
    missing = [f for f in ANSWER_FIELDS if not isinstance(answer, dict) or f not in answer]
    if missing:
        raise CommandError(
            f"claim {claim['name']}: the answer is not a verdict (it has no {missing[0]!r}): "
            "is --url a gate service?"
        )
    return dict(answer)


def post_claim(client: GateClient, claim: dict[str, Any], timeout: float, wait_s: float) -> Any:
    """POST one claim, waiting ``timeout`` seconds. Without an answer in that time the
    claim is not posted again: the service may be evaluating it still, or have stored
    it, so its stored verdict is looked up for ``wait_s`` more (the server's limit plus
    a margin); none found is one error line (exit 2), never a second evaluation."""
    name = claim["name"]
    try:
        return _answer(claim, client.post_once("/claims", f"claim {name}", claim, timeout=timeout))
    except ServiceNoAnswer as exc:
        found = stored_verdict(client, claim, time.monotonic() + wait_s)
        if found is not None:
            return found
        raise CommandError(
            f"{exc}; the service stored no verdict for this spec of claim {name} within "
            f"{wait_s:g} s more, and the claim was not posted again (it may have run past "
            "the server's time limit: see its reason with `gate check` later, or make it "
            "cheaper)"
        ) from exc


def _origin(url: str) -> tuple[str, str, int | None]:
    parsed = httpx.URL(url)
    return parsed.scheme, parsed.host, parsed.port


def _token_for(args: argparse.Namespace) -> str | None:
    """The token to fetch a ``--compare`` URL with: the service's own, and only when the URL
    is on the service's origin (scheme, host and port), so it never goes elsewhere."""
    source = args.compare
    if not source.startswith(("http://", "https://")):
        return None
    settings = load_settings()
    url = args.url if args.url is not None else settings.url
    token = args.token if args.token is not None else settings.token
    try:
        same = isinstance(url, str) and _origin(source) == _origin(url)
    except (httpx.InvalidURL, ValueError):
        return None
    return token if same else None


def read_stored(client: GateClient, claim: dict[str, Any]) -> dict[str, Any]:
    """``--stored``: the verdict the service holds for exactly this claim spec on its
    current data, read with GET only (a read token is enough); none is one error line."""
    found = stored_verdict(client, claim, time.monotonic())
    if found is None:
        raise CommandError(
            f"claim {claim['name']}: the service holds no current verdict for this spec (it is "
            "not registered, its latest version differs from the file, or its verdict is "
            "stale); an admin posts it with `gate check FILE` and an admin token"
        )
    return found


def _check(args: argparse.Namespace) -> int:
    started = time.monotonic()
    claims = load_claims(Path(args.file))
    if args.base_url is not None and not args.base_url.startswith(("http://", "https://")):
        raise CommandError(f"--base-url: expected an http:// or https:// URL, got {args.base_url!r}")
    junit_path = Path(args.junit) if args.junit else None
    markdown_path = Path(args.markdown) if args.markdown else None
    json_path = Path(args.json) if args.json else None
    summary = os.environ.get(STEP_SUMMARY) or None
    summary_path = Path(summary) if summary else None
    for path, option in (
        (junit_path, "--junit"),
        (markdown_path, "--markdown"),
        (json_path, "--json"),
        (summary_path, f"${STEP_SUMMARY}"),
    ):
        if path is not None:
            writable(path, option)
    # the baseline is read before any claim is posted: a bad one costs no claim version
    baseline = None if args.compare is None else check_compare.load(args.compare, _token_for(args))
    outcomes: list[Outcome] = []
    pending = 0
    # a refused claim or a lost service (ServiceRefused / ServiceError) is exit 2, via main
    with connect(args, retries=args.retries) as client:
        health = client.health()
        timeout, wait_s = claim_timeout(health, args.timeout), claim_timeout(health, None)
        for claim in posting_order(claims):
            previous = None if args.stored else latest_spec(client, claim["name"])
            try:
                verdict = (
                    read_stored(client, claim)
                    if args.stored
                    else post_claim(client, claim, timeout, wait_s)
                )
            except ServiceRefused as exc:
                if exc.status != REFUSED_STATUS or claim.get("expect") != "refused":
                    raise
                refusal = refusal_text(exc.detail)
                outcomes.append(Outcome(claim, {"claim": claim["name"]}, True, refusal))
                print(refused_line(claim))
                for extra in wrapped(f"refused: {refusal}"):
                    print(extra)
                continue
            if "verdict" not in verdict:  # preregistered only: nothing to judge yet
                print(f"reg  {claim['name']:<36} registered (version {verdict['claim_version']})")
                for extra in bump_lines(previous, claim, verdict):
                    print(extra)
                outcomes.append(Outcome(claim, verdict, None))
                continue
            waiting = undecided(verdict, claim)
            ok = waiting or judged(verdict) == (claim.get("expect") or "pass")
            outcomes.append(Outcome(claim, verdict, ok))
            print(line(verdict, ok, waiting=waiting))
            for extra in bump_lines(previous, claim, verdict):
                print(extra)
            if waiting:
                pending += 1
            if claim.get("expect") == "refused":
                print(
                    *wrapped("expected the service to refuse this claim (422); it gave a verdict"),
                    sep="\n",
                )
            for extra in explained_lines(verdict, claim):
                print(extra)
    if junit_path is not None:
        try:
            write_junit(junit_path, outcomes, time.monotonic() - started)
        except OSError as exc:
            raise CommandError(f"--junit {junit_path}: {exc.strerror or exc}") from exc
    if markdown_path is not None or summary_path is not None:
        text = (
            markdown(outcomes, source=str(args.file), base_url=args.base_url)
            if baseline is None
            else check_compare.compared_markdown(
                outcomes, baseline, source=str(args.file), base_url=args.base_url
            )
        )
        if markdown_path is not None and not (
            summary_path is not None and _same_file(markdown_path, summary_path)
        ):
            _write(markdown_path, "--markdown", text)
        if summary_path is not None:
            _write(summary_path, f"${STEP_SUMMARY}", text, append=True)
    if json_path is not None:
        text = json.dumps(check_compare.verdict_set(outcomes), indent=2, ensure_ascii=False)
        _write(json_path, "--json", text + "\n")
    judged_ = [o for o in outcomes if o.judged]
    mismatches = sum(not o.ok for o in judged_)
    tail = f"; {pending} interim, not decided yet (exit 3)" if pending else ""
    print(
        f"{len(judged_) - mismatches - pending} of {len(judged_)} verdicts as expected{tail}",
        file=sys.stderr,
    )
    if mismatches:
        return EXIT_MISMATCH
    return EXIT_INTERIM if pending else EXIT_OK


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    c = sub.add_parser("check", help="post a claim file and gate on the verdicts (CI)")
    c.add_argument("file", help="a YAML or JSON claim file")
    c.add_argument("--junit", default=None, help="also write a JUnit XML report here")
    c.add_argument(
        "--markdown",
        default=None,
        metavar="FILE",
        help="also write a Markdown summary table here (for a PR comment); it is appended "
        f"to ${STEP_SUMMARY} as well when that is set",
    )
    c.add_argument(
        "--base-url",
        default=None,
        metavar="URL",
        help="in the Markdown, link each claim to its page under URL (the dashboard's "
        "address as readers reach it, e.g. https://gate.lab.example)",
    )
    c.add_argument(
        "--compare",
        default=None,
        metavar="FILE|URL",
        help="in the Markdown, compare with a baseline verdict set (what --json writes, or "
        "GET /verdicts), from a file or an http(s) URL: verdict changes first, then the "
        "unchanged ones; the exit code stays this run's",
    )
    c.add_argument(
        "--json",
        default=None,
        metavar="FILE",
        help="also write this run's verdicts as JSON here (a baseline for --compare)",
    )
    c.add_argument(
        "--stored",
        action="store_true",
        help="post nothing: judge the verdicts the service already holds for exactly these "
        "claim specs (GET only, so a read token is enough; one it lacks is exit 2)",
    )
    c.add_argument("--retries", type=int, default=3)
    c.add_argument(
        "--timeout",
        type=float,
        default=None,
        metavar="S",
        help="seconds to wait for one claim's verdict (default: the server's claim time "
        "limit, which /healthz states, plus 30 s); a claim without an answer by then is "
        "looked up, never posted again",
    )
    add_connection_args(c)
    c.set_defaults(handler=check)
