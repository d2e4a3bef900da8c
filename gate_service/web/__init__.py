"""The dashboard: server-rendered pages (Jinja2) with server-side SVG plots (matplotlib).

`router` holds every page; the app includes it before the JSON API's routers, so
that ``/claims/{name}`` and ``/experiments/{name}`` serve the page to a request that
prefers HTML and the JSON to any other (see `negotiation`).
"""

from __future__ import annotations

from fastapi import APIRouter

from . import actions, auth, pages

router = APIRouter()
router.include_router(auth.router)
router.include_router(pages.router)
router.include_router(pages.negotiated)
router.include_router(actions.router)

__all__ = ["router"]
