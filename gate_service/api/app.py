"""The FastAPI application: routers, the domain-error handler, the body limit, the
unknown-query check, and the offline /docs and /redoc."""

from __future__ import annotations

from fastapi import Depends, FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse

from schemas.jsonbody import MAX_JSON_DEPTH, renderable
from schemas.messages import plain_errors

from .. import __version__, web
from ..db.engine import Database
from ..errors import GateError
from ..settings import Settings, get_settings
from .docs import install_docs, install_openapi
from .faults import HardeningMiddleware, StoreFaults
from .limits import BodyLimitMiddleware, JsonBodyGuardMiddleware
from .query import reject_unknown_query
from .routes import claims, entities, experiments, health, protocols, results, tokens
from .security import SecurityMiddleware, redacted

_DESCRIPTION = """Certifies or refutes claims about cross-embodiment robot learning.

The flow: register an experiment (`POST /experiments`), upsert the entities its unit keys
name (`PUT /entities/{kind}/{name}`), post result rows in batches
(`POST /experiments/{name}/results`), then post a claim (`POST /claims`): the answer is
its Verdict. Each request body below carries a worked example.

**Auth.** While no token exists the service runs open (on loopback only). Once one exists,
every route that names a role needs `Authorization: Bearer <token>` with that role or a
higher one (read < producer < admin); `gate token create --role ROLE` prints one.
`/healthz`, `/docs`, `/redoc` and `/openapi.json` never need a token.

**Errors** are JSON `{"detail": ...}`: a message, or for invalid input a list of errors
located by path. An unknown query parameter is a 422 too. Nothing is partially written.

**Limits on every JSON body**, checked before anything is parsed or stored: at most
`GATE_MAX_BODY_BYTES` bytes (413 beyond); arrays and objects nested at most {depth} deep
(the top level counts 1); every string encodable as UTF-8 (a lone surrogate such as
`"\\ud800"` is refused); every integer within the signed 64-bit range. Each is a 422
located like any invalid input (`loc` is the path of the string or the integer).
""".replace("{depth}", str(MAX_JSON_DEPTH))


async def _gate_error(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, GateError)
    return JSONResponse({"detail": redacted(renderable(exc.detail))}, status_code=exc.status_code)


async def _invalid_request(_request: Request, exc: Exception) -> JSONResponse:
    """FastAPI's 422, rendered whatever the input was: the errors echo the input, and a
    NaN, an infinity or a lone surrogate in it would make the answer itself fail."""
    assert isinstance(exc, RequestValidationError)
    # a token sent where it does not belong (``?token=gate_...``) is never echoed back
    errors = plain_errors([dict(e) for e in exc.errors()])
    return JSONResponse({"detail": redacted(renderable(jsonable_encoder(errors)))}, 422)


def create_app(settings: Settings | None = None, database: Database | None = None) -> FastAPI:
    settings = settings or get_settings()
    database = database or Database.from_settings(settings)
    app = FastAPI(
        title="the gate",
        version=__version__,
        description=_DESCRIPTION,
        # served by install_docs from packaged assets, not from a CDN
        docs_url=None,
        redoc_url=None,
        dependencies=[Depends(reject_unknown_query)],
    )
    install_docs(app)
    install_openapi(app)
    app.state.database = database
    app.state.settings = settings
    app.add_exception_handler(GateError, _gate_error)
    app.add_exception_handler(RequestValidationError, _invalid_request)
    # inside the body limit (added after it, so outside), which bounds what it buffers
    app.add_middleware(JsonBodyGuardMiddleware, max_depth=MAX_JSON_DEPTH)
    app.add_middleware(
        BodyLimitMiddleware, max_bytes=settings.max_body_bytes, timeout_s=settings.body_timeout_s
    )
    app.add_middleware(SecurityMiddleware, settings=settings, database=database)
    # outermost of ours: frame headers, store faults as 503, other errors as a JSON 500,
    # OPTIONS and 405 with every method of the path
    app.state.store_faults = StoreFaults()
    app.add_middleware(HardeningMiddleware, fastapi_app=app, faults=app.state.store_faults)
    # the pages first: at /claims/{name} and /experiments/{name} they take requests for HTML
    app.include_router(web.router)
    for module in (health, experiments, protocols, entities, results, claims, tokens):
        app.include_router(module.router)
    return app
