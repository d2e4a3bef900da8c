"""The error answers the routes document in /openapi.json, one shared definition each.

Every error is ``{"detail": ...}`` (``schemas.responses.ErrorDetail``). A router or a
route picks the answers that can happen to it, e.g.
``APIRouter(responses=errors(401, 403, 422))`` and
``@router.post(..., responses=errors(409, notes={409: "what conflicts"}))``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from schemas.responses import ErrorDetail

_ANSWERS: dict[int, tuple[str, Any]] = {
    401: (
        "No bearer token, or an unknown or revoked one (once any token exists, every route "
        "that names a role needs one; send Authorization: Bearer <token>)",
        "this route needs a bearer token with role 'read' or higher",
    ),
    403: (
        "The token's role is below the route's (read < producer < admin)",
        "this route needs role 'admin'; the token has 'read'",
    ),
    404: (
        "The named experiment or claim is not registered",
        "experiment 'embodiment.pairwise.v1' is not registered",
    ),
    409: (
        "The request conflicts with what is stored; nothing was written",
        "experiment 'embodiment.pairwise.v1' is already registered with a different spec; "
        "register the changed spec under a new name (e.g. a .v2 suffix)",
    ),
    413: (
        "The request body is over the service's limit (or a batch over 10,000 rows)",
        "request body exceeds the limit of 33554432 bytes",
    ),
    503: (
        "The store is at fault (a full disk, a lost database connection): nothing was "
        "stored; the Retry-After header says when to try again",
        "the SQLite store failed: database or disk is full; nothing of this request was "
        "stored, retry later",
    ),
    422: (
        "Invalid input, each error located by its path (body, query or path); an unknown "
        "query parameter is one too. Nothing was written",
        [
            {
                "loc": ["query", "limt"],
                "msg": "unknown query parameter 'limt'; this route takes: after, format, limit",
                "type": "extra_forbidden",
            }
        ],
    ),
}

#: the codes this module documents
CODES = tuple(sorted(_ANSWERS))


def errors(*codes: int, notes: Mapping[int, str] | None = None) -> dict[int | str, dict[str, Any]]:
    """The ``responses=`` entries for ``codes``; ``notes`` replace the shared description
    of a code for one route (say what conflicts, what is not found)."""
    notes = notes or {}
    unknown = sorted((set(codes) | set(notes)) - set(_ANSWERS))
    if unknown:
        raise ValueError(f"codes: {unknown} are not among the documented errors {CODES}")
    stray = sorted(set(notes) - set(codes))
    if stray:
        raise ValueError(f"notes: {stray} are not among the codes {list(codes)}")
    out: dict[int | str, dict[str, Any]] = {}
    for code in codes:
        description, example = _ANSWERS[code]
        out[code] = {
            "model": ErrorDetail,
            "description": notes.get(code, description),
            "content": {"application/json": {"example": {"detail": example}}},
        }
    return out
