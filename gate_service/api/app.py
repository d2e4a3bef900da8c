"""The FastAPI application: routers, the domain-error handler, the body limit."""

from __future__ import annotations

from fastapi import FastAPI, Request
from fastapi.responses import JSONResponse

from .. import __version__
from ..db.engine import Database
from ..errors import GateError
from ..settings import Settings, get_settings
from .limits import BodyLimitMiddleware
from .routes import claims, entities, experiments, health, results


async def _gate_error(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, GateError)
    return JSONResponse({"detail": exc.detail}, status_code=exc.status_code)


def create_app(settings: Settings | None = None, database: Database | None = None) -> FastAPI:
    settings = settings or get_settings()
    database = database or Database(
        settings.database_url, busy_timeout_ms=settings.sqlite_busy_timeout_ms
    )
    app = FastAPI(
        title="the gate",
        version=__version__,
        description="Certifies or refutes claims about cross-embodiment robot learning.",
    )
    app.state.database = database
    app.state.settings = settings
    app.add_exception_handler(GateError, _gate_error)
    app.add_middleware(BodyLimitMiddleware, max_bytes=settings.max_body_bytes)
    for module in (health, experiments, entities, results, claims):
        app.include_router(module.router)
    return app
