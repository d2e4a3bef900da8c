"""Unknown query parameters are errors: ``?limt=10`` is a 422 naming ``limt``, not a
silently ignored typo that returns the default page.

``reject_unknown_query`` is an app-wide dependency: for the route that matched, it
compares the request's query parameters with those the route (and its dependencies)
declare, so a route opts in by declaring its parameters, as FastAPI routes do anyway.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import Query, Request
from fastapi.dependencies.models import Dependant
from fastapi.exceptions import RequestValidationError
from fastapi.routing import APIRoute
from pydantic import BaseModel

#: The largest cursor: the largest row id the stores hold (their keys are SQL INTEGER,
#: 32-bit on PostgreSQL, whose driver refuses a larger value outright).
MAX_CURSOR = 2**31 - 1
#: A page cursor (``?after=``): the ``next_after`` of the previous page, 0 for the first.
Cursor = Annotated[
    int,
    Query(
        ge=0, le=MAX_CURSOR, description="cursor: the next_after of the last page (0 to 2**31 - 1)"
    ),
]


def declared_query(dependant: Dependant) -> frozenset[str]:
    """The query parameter names (aliases) a route's dependency tree declares; a query
    parameter model (``Annotated[Model, Query()]``) declares its fields."""
    names: set[str] = set()
    pending = [dependant]
    while pending:
        current = pending.pop()
        pending.extend(current.dependencies)
        for field in current.query_params:
            model = field.field_info.annotation
            if isinstance(model, type) and issubclass(model, BaseModel):
                names.update(f.alias or n for n, f in model.model_fields.items())
            else:
                names.add(field.alias)
    return frozenset(names)


async def reject_unknown_query(request: Request) -> None:
    """422 when the request carries a query parameter its route does not declare.

    ``async`` although it awaits nothing: FastAPI runs a plain ``def`` dependency in the
    thread pool, and this one, on every request of every route, was a hand-off to a
    worker thread and back for a few dictionary lookups.
    """
    _refuse_nul(request)
    route = request.scope.get("route")
    if not isinstance(route, APIRoute) or not request.query_params:
        return
    known = declared_query(route.dependant)
    takes = ", ".join(sorted(known)) or "none"
    unknown = dict.fromkeys(k for k in request.query_params if k not in known)
    if unknown:
        raise RequestValidationError(
            [
                {
                    "type": "extra_forbidden",
                    "loc": ("query", name),
                    "msg": f"unknown query parameter {name!r}; this route takes: {takes}",
                    "input": _value(request.query_params.getlist(name)),
                }
                for name in unknown
            ]
        )


def _refuse_nul(request: Request) -> None:
    """422 for NUL in a path or query parameter: PostgreSQL refuses it in a text
    comparison (a 500 there), and no name the gate stores holds one."""
    located = [("path", k, v) for k, v in request.path_params.items() if "\x00" in str(v)]
    if "%00" in request.url.query:
        located += [("query", k, v) for k, v in request.query_params.multi_items() if "\x00" in v]
    if located:
        raise RequestValidationError(
            [
                {
                    "type": "string_nul",
                    "loc": (where, name),
                    "msg": "holds a NUL character (U+0000), which no name the gate stores holds",
                    "input": str(value).replace("\x00", "\\u0000"),
                }
                for where, name, value in located
            ]
        )


def _value(values: list[str]) -> str | list[str]:
    return values[0] if len(values) == 1 else values
