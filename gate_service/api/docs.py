"""The API's own documentation: Swagger UI at /docs and ReDoc at /redoc, served offline.

FastAPI's default pages load their JavaScript and CSS from a CDN, so they are blank on
a machine without internet. The same assets ship inside the ``fastapi-offline`` package;
the service serves them from there, under ``/docs/assets``. Like FastAPI's own pages,
these are plain routes without dependencies: they need no token.

Routes that read their body raw (ingestion parses the bytes once, itself) declare the
body's model with ``raw_json_body(Model)``; ``install_openapi`` then adds that model and
the models it refers to as component schemas of ``/openapi.json``.
"""

from __future__ import annotations

from importlib.resources import files
from typing import Any

from fastapi import FastAPI
from fastapi.openapi.docs import (
    get_redoc_html,
    get_swagger_ui_html,
    get_swagger_ui_oauth2_redirect_html,
)
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel
from pydantic.json_schema import models_json_schema
from starlette.requests import Request
from starlette.responses import HTMLResponse

ASSETS_URL = "/docs/assets"
#: the assets' folder inside the fastapi-offline distribution
ASSETS_DIR = files("fastapi_offline") / "static"
_COMPONENT_REF = "#/components/schemas/{model}"

#: models of raw bodies, by component name, added to every app's OpenAPI document
_RAW_BODIES: dict[str, type[BaseModel]] = {}


def raw_json_body(model: type[BaseModel]) -> dict[str, Any]:
    """``openapi_extra`` for a route that reads its JSON body itself: the body is ``model``."""
    _RAW_BODIES[model.__name__] = model
    return {
        "requestBody": {
            "required": True,
            "content": {
                "application/json": {
                    "schema": {"$ref": _COMPONENT_REF.format(model=model.__name__)}
                }
            },
        }
    }


def install_docs(app: FastAPI) -> None:
    """Serve /docs, /docs/oauth2-redirect and /redoc with local assets (the app must be
    created with ``docs_url=None, redoc_url=None``)."""
    app.mount(ASSETS_URL, StaticFiles(directory=str(ASSETS_DIR)), name="docs-assets")
    title = app.title

    def _root(request: Request) -> str:
        return str(request.scope.get("root_path", ""))

    async def swagger(request: Request) -> HTMLResponse:
        root = _root(request)
        return get_swagger_ui_html(
            openapi_url=f"{root}{app.openapi_url}",
            title=f"{title} - Swagger UI",
            swagger_js_url=f"{root}{ASSETS_URL}/swagger-ui-bundle.js",
            swagger_css_url=f"{root}{ASSETS_URL}/swagger-ui.css",
            swagger_favicon_url=f"{root}{ASSETS_URL}/favicon.png",
            oauth2_redirect_url=f"{root}/docs/oauth2-redirect",
            # no badge from the online validator: the page makes no request off this host
            swagger_ui_parameters={"validatorUrl": None},
        )

    async def oauth2_redirect(_request: Request) -> HTMLResponse:
        return get_swagger_ui_oauth2_redirect_html()

    async def redoc(request: Request) -> HTMLResponse:
        root = _root(request)
        return get_redoc_html(
            openapi_url=f"{root}{app.openapi_url}",
            title=f"{title} - ReDoc",
            redoc_js_url=f"{root}{ASSETS_URL}/redoc.standalone.js",
            redoc_favicon_url=f"{root}{ASSETS_URL}/favicon.png",
            with_google_fonts=False,
        )

    app.add_route("/docs", swagger, include_in_schema=False)
    app.add_route("/docs/oauth2-redirect", oauth2_redirect, include_in_schema=False)
    app.add_route("/redoc", redoc, include_in_schema=False)


def install_openapi(app: FastAPI) -> None:
    """Make ``app.openapi()`` also hold the component schemas of the raw bodies."""
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is not None:
            return app.openapi_schema
        document = generate()
        if _RAW_BODIES:
            _, definitions = models_json_schema(
                [(model, "validation") for model in _RAW_BODIES.values()],
                ref_template=_COMPONENT_REF,
            )
            components = document.setdefault("components", {}).setdefault("schemas", {})
            for name, schema in definitions.get("$defs", {}).items():
                if components.setdefault(name, schema) != schema:
                    raise RuntimeError(f"OpenAPI: two different component schemas named {name}")
        return document

    app.openapi = openapi  # type: ignore[method-assign]
