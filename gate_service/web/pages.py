"""The dashboard's pages: ``/``, ``/claims/{name}``, ``/experiments/{name}``.

Each needs the ``read`` role once a token exists (the bearer header, or the
``gate_token`` cookie the login form sets); query parameters are filters and sort
keys of plain links and GET forms, so no page needs JavaScript.
"""

from __future__ import annotations

from datetime import datetime
from typing import Annotated
from urllib.parse import urlencode

import yaml
from fastapi import APIRouter, HTTPException, Query, Request, Response
from fastapi.responses import HTMLResponse
from starlette.concurrency import run_in_threadpool

from schemas import ClaimSpec, Verdict

from ..api.deps import DatabaseDep, ReadRole
from ..api.evaluating import in_pool
from ..db import experiments as experiment_store
from ..db import results as result_store
from ..db import tokens
from ..db.engine import Database
from ..errors import Invalid, NotFound
from ..verdicts import board, refusals, service
from . import actions, views
from .distribution import DrawsStopped
from .negotiation import NegotiatedPageRoute, PageRoute
from .plots import note_svg
from .render import page

router = APIRouter(route_class=PageRoute, include_in_schema=False)
#: pages at paths the JSON API also serves: only for requests that prefer HTML
negotiated = APIRouter(route_class=NegotiatedPageRoute, include_in_schema=False)

UNITS_PER_PAGE = 50


def _moment(text: str) -> datetime:
    return datetime.fromisoformat(text.replace("Z", "+00:00"))


def _spec_yaml(spec: object) -> str:
    dumped = spec.model_dump(mode="json", exclude_none=True)  # type: ignore[attr-defined]
    text: str = yaml.safe_dump(dumped, sort_keys=False, allow_unicode=True, width=88)
    return text


def _choice(name: str, value: str | None, allowed: tuple[str, ...]) -> str | None:
    if value in (None, ""):
        return None
    if value not in allowed:
        raise Invalid(f"query.{name}: {value!r} is not one of {', '.join(allowed)}")
    return value


def _specs(database: Database) -> dict[str, ClaimSpec]:
    return {info.name: info.spec for info in service.list_claims(database)}


def _dashboard_context(
    database: Database,
    experiment: str | None,
    verdict: str | None,
    stale: str | None,
    sort: str | None,
    order: str | None,
) -> dict[str, object]:
    verdict = _choice("verdict", verdict, views.VERDICTS)
    stale_text = _choice("stale", stale, ("true", "false"))
    sort_key = _choice("sort", sort, views.SORT_KEYS) or "name"
    descending = (_choice("order", order, ("asc", "desc")) or "asc") == "desc"
    experiment = experiment or None
    everything = board.dashboard(database)
    shown = board.dashboard(
        database,
        experiment=experiment,
        verdict=verdict,  # type: ignore[arg-type]
        stale=None if stale_text is None else stale_text == "true",
    )
    specs = _specs(database)
    rows = views.sort_rows(
        (views.row(v, specs.get(v.claim)) for v in shown.verdicts), sort_key, descending
    )
    with database.session() as session:
        names = [info.spec.name for info in experiment_store.list_all(session)]
    registered = set(specs)
    refused = [
        r for r in refusals.list_all(database)
        if r.name not in registered and (experiment is None or r.experiment == experiment)
    ]
    filters = {"experiment": experiment, "verdict": verdict, "stale": stale_text}

    def link(**change: str | None) -> str:
        query = {**filters, "sort": sort_key, "order": "desc" if descending else "asc", **change}
        kept = {k: v for k, v in query.items() if v}
        return "/" + (f"?{urlencode(kept)}" if kept else "")

    def sort_link(key: str) -> str:
        flip = "asc" if (key == sort_key and descending) else "desc"
        if key != sort_key:
            flip = "desc" if key in ("estimate", "mde", "units", "stale") else "asc"
        return link(sort=key, order=flip)

    return {
        "summary": everything.summary,
        "rows": rows,
        "plotted": sum(r.plotted for r in rows),
        "unplotted": [r for r in rows if not r.plotted],
        "forest": views.forest(rows),
        "unevaluated": shown.summary.unevaluated,
        "refused": refused,
        "experiments": names,
        "filters": filters,
        "sort": sort_key,
        "descending": descending,
        "link": link,
        "sort_link": sort_link,
        "views": views,
    }


@router.get("/", response_class=HTMLResponse, dependencies=[ReadRole])
async def dashboard_page(
    request: Request,
    database: DatabaseDep,
    experiment: Annotated[str | None, Query()] = None,
    verdict: Annotated[str | None, Query()] = None,
    stale: Annotated[str | None, Query()] = None,
    sort: Annotated[str | None, Query()] = None,
    order: Annotated[str | None, Query()] = None,
) -> HTMLResponse:
    """Summary counts, one row per claim (filterable, sortable) and the forest plot."""
    context = await run_in_threadpool(
        _dashboard_context, database, experiment, verdict, stale, sort, order
    )
    return page(request, "dashboard.html", {"title": "Verdicts", **context})


def _reevaluate_command(base_url: str, name: str, database: Database) -> str:
    """The command that re-evaluates claim `name` (with a token once the service has one)."""
    with database.session() as session:
        open_mode = not tokens.any_configured(session)
    auth = "" if open_mode else '-H "Authorization: Bearer $GATE_TOKEN" '
    return f"curl -X POST {auth}{base_url.rstrip('/')}/claims/{name}/evaluate"


def _claim_context(
    database: Database, name: str, base_url: str = "", token: str | None = None
) -> dict[str, object]:
    info = service.get_claim(database, name)  # NotFound: the 404 page
    latest: Verdict | None = next(
        (v for v in board.dashboard(database).verdicts if v.claim == name), None
    )
    history = board.history(database, name)
    refused = refusals.get(database, name)
    context: dict[str, object] = {
        # a post refused after this version was stored: the page says so
        "refusal": refused if refused and refused.refused_at >= _moment(info.created_at) else None,
        "info": info,
        "spec_yaml": _spec_yaml(info.spec),
        "verdict": latest,
        "history": history,
        "views": views,
        "pass_rule": views.pass_rule(info.spec),
    }
    if latest is not None:
        context.update(
            tests=views.test_entries(latest.tests),
            baselines=views.baseline_table(latest),
            histogram_note=views.histogram_note(latest),
            histogram_caption=views.histogram_caption(latest),
            units_needed=views.units_needed_text(latest, info.spec),
        )
        if latest.stale:
            admin = actions.admin_token(database, token)
            context.update(
                reevaluate_command=_reevaluate_command(base_url, name, database),
                reevaluate_check=None if admin is None else actions.form_check(admin, name),
            )
    return context


@negotiated.get(
    "/claims/{name}", response_class=HTMLResponse, dependencies=[ReadRole]
)
async def claim_page(request: Request, name: str, database: DatabaseDep) -> HTMLResponse:
    """The spec, the latest verdict with its tests, baselines, bootstrap histogram and
    power, and the verdict history."""
    try:
        context = await run_in_threadpool(
            _claim_context, database, name, str(request.base_url), actions.presented_token(request)
        )
    except NotFound:
        refused = await run_in_threadpool(refusals.get, database, name)
        if refused is None:
            raise
        refused_context = {"refusal": refused, "spec_yaml": _spec_yaml(refused.spec)}
        return page(request, "refused.html", {"title": name, **refused_context})
    return page(request, "claim.html", {"title": name, **context})


def _experiment_context(database: Database, name: str, number: int) -> dict[str, object]:
    with database.session() as session:
        info = experiment_store.get(session, name)  # NotFound: the 404 page
        table = result_store.unit_table(session, name)
    pages = max(1, -(-len(table.units) // UNITS_PER_PAGE))
    if number > pages:
        raise Invalid(f"query.page: {number} is past the last page ({pages})")
    start = (number - 1) * UNITS_PER_PAGE
    spec = info.spec
    claims = [views.row(v, None) for v in board.dashboard(database, experiment=name).verdicts]
    waiting = [
        c.name
        for c in service.list_claims(database)
        if c.experiment == name and c.name not in {r.name for r in claims}
    ]
    return {
        "info": info,
        "spec_yaml": _spec_yaml(spec),
        "table": table,
        "units": table.units[start : start + UNITS_PER_PAGE],
        "page_number": number,
        "pages": pages,
        "first_unit": start + 1 if table.units else 0,
        "last_unit": min(start + UNITS_PER_PAGE, len(table.units)),
        "measure_names": list(spec.measures),
        "covariate_names": list(spec.covariates),
        "claims": claims,
        "waiting": waiting,
        "csv_url": f"/experiments/{name}/results?format=csv",
        "views": views,
    }


@negotiated.get(
    "/experiments/{name}", response_class=HTMLResponse, dependencies=[ReadRole]
)
async def experiment_page(
    request: Request,
    name: str,
    database: DatabaseDep,
    page_number: Annotated[int, Query(alias="page", ge=1)] = 1,
) -> HTMLResponse:
    """The spec, counts, the unit table (paginated), the CSV link and its claims."""
    context = await run_in_threadpool(_experiment_context, database, name, page_number)
    return page(request, "experiment.html", {"title": name, **context})


def _histogram(database: Database, name: str) -> str | tuple[ClaimSpec, Verdict]:
    """The SVG of the claim's histogram when it needs no evaluation (a note, or cached),
    else the claim version and verdict whose draws must be recomputed."""
    info = service.get_claim(database, name)
    latest = next((v for v in board.dashboard(database).verdicts if v.claim == name), None)
    if latest is None:
        return note_svg(f"claim {name!r} has no verdict yet")
    note = views.histogram_note(latest)
    if note is not None:
        return note_svg(note)
    return views.cached_histogram(latest) or (info.spec, latest)


def _svg(svg: str, status_code: int = 200, **headers: str) -> Response:
    return Response(
        svg,
        status_code=status_code,
        media_type="image/svg+xml",
        headers={"cache-control": "no-store", **headers},
    )


@router.get("/claims/{name}/bootstrap.svg", dependencies=[ReadRole])
async def bootstrap_histogram(name: str, database: DatabaseDep, request: Request) -> Response:
    """The latest verdict's bootstrap distribution, recomputed (the slow part of a claim
    page, so the page loads at once and the image follows). The evaluation that recomputes
    it runs as a claim's does, in the evaluation pool under its time limit; a busy pool or
    an evaluation stopped at the limit is a 503 whose image says so."""
    found = await run_in_threadpool(_histogram, database, name)
    if isinstance(found, str):
        return _svg(found)
    spec, latest = found
    try:
        svg = await in_pool(request, lambda pool: views.histogram(database, spec, latest, pool))
    except HTTPException as exc:  # the pool is busy: every worker and waiting place taken
        return _svg(note_svg(str(exc.detail)), exc.status_code, **(exc.headers or {}))
    except DrawsStopped as exc:
        return _svg(note_svg(str(exc.detail)), exc.status_code)
    return _svg(svg)
