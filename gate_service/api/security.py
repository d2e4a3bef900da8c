"""What stops a web page from using the service through its visitor's browser.

Open mode (no token exists, loopback only) trusts whoever can reach the port. A browser
on the same machine can reach it too, on behalf of any page it shows, so before a request
reaches a route this ASGI middleware refuses:

- a ``Host`` that is not the bound address, loopback or a configured name, while the
  service is open (400): a page on ``evil.example`` whose name is re-pointed at
  127.0.0.1 (DNS rebinding) sends ``Host: evil.example``;
- a write (any method but GET, HEAD, OPTIONS) whose ``Origin`` is another origin, or
  whose ``Sec-Fetch-Site`` is not ``same-origin`` / ``none`` (403): a cross-site form or
  ``fetch`` always sends them; command-line clients send neither;
- a write with a body that is not ``application/json``, or declares a charset other than
  UTF-8 (415), except the dashboard's
  own forms (``/login``, ``/logout``, a claim page's ``/claims/{name}/reevaluate``): a
  page may send ``text/plain``, a form encoding or
  no type without asking the browser's CORS preflight, never ``application/json``.

No CORS headers are sent unless ``GATE_ALLOWED_ORIGINS`` names origins; those origins may
then also write. The log filter here keeps tokens out of every log line.
"""

from __future__ import annotations

import copy
import ipaddress
import json
import logging
import re
from functools import lru_cache
from typing import Any
from urllib.parse import urlsplit

import anyio.to_thread
from starlette.middleware.cors import CORSMiddleware

from ..db import tokens
from ..db.engine import Database
from ..settings import Settings
from .limits import DRAIN_BYTES

Scope = dict[str, Any]

#: Methods that change nothing: no origin or content-type check.
SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
#: The dashboard's own form posts (``gate_service.web.auth``); they are same-origin
#: checked like every write, but carry a form body by design.
FORM_PATHS = frozenset({"/login", "/logout"})
#: The claim page's re-evaluate button (``gate_service.web.actions``, which checks its
#: admin token and form check).
FORM_PATH_PATTERN = re.compile(r"/claims/[a-z0-9][a-z0-9._-]{0,127}/reevaluate")
JSON_MEDIA_TYPE = "application/json"
#: Names that always mean this machine.
LOOPBACK_NAMES = frozenset({"localhost"})
#: Sec-Fetch-Site values of a request the service's own pages (or the user) made.
SAME_ORIGIN_FETCH = frozenset({"same-origin", "none"})
DEFAULT_PORTS = {"http": 80, "https": 443}


@lru_cache(maxsize=256)  # asked on every request (the binding, the Host header)
def is_loopback(host: str) -> bool:
    host = host.strip("[]")
    if host.lower() in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def open_mode_allowed(settings: Settings) -> bool:
    """Whether the service may run open (no token) where it is bound.

    ``gate serve`` refuses to start open on another address; this also covers the last
    token being revoked while the service listens on one. Unknown binding (in-process
    apps in tests) keeps the old rule: open.
    """
    return settings.bind_host is None or is_loopback(settings.bind_host)


def split_host(value: str) -> tuple[str, int | None]:
    """``host[:port]`` (IPv6 in brackets) → lower-case host without brackets, port."""
    value = value.strip().lower()
    if value.startswith("["):
        host, _, rest = value[1:].partition("]")
        port = rest[1:] if rest.startswith(":") else ""
    elif value.count(":") == 1:
        host, _, port = value.partition(":")
    else:
        host, port = value, ""
    return host, int(port) if port.isdigit() else None


def _header(scope: Scope, name: bytes) -> str | None:
    for key, value in scope.get("headers", []):
        if key == name:
            return bytes(value).decode("latin-1")
    return None


def _has_body(scope: Scope) -> bool:
    length = _header(scope, b"content-length")
    if length is not None:
        return length.strip() != "0"
    return _header(scope, b"transfer-encoding") is not None


class SecurityMiddleware:
    def __init__(self, app: Any, settings: Settings, database: Database) -> None:
        self.database = database
        # Only a loopback binding can be open (see `open_mode_allowed`); elsewhere the
        # routes refuse requests without a token, whatever their Host.
        self.check_host = settings.bind_host is not None and is_loopback(settings.bind_host)
        self.allowed_origins = frozenset(o.rstrip("/").lower() for o in settings.allowed_origins)
        names = {name.lower() for name in settings.allowed_hosts}
        if settings.bind_host is not None:
            names.add(settings.bind_host.strip("[]").lower())
        self.allowed_host_names = frozenset(names)
        self.app: Any = app
        if settings.allowed_origins:
            self.app = CORSMiddleware(
                app,
                allow_origins=sorted(self.allowed_origins),
                allow_methods=["GET", "HEAD", "POST", "PUT", "DELETE"],
                allow_headers=["authorization", "content-type"],
            )

    def _host_allowed(self, host: str | None) -> bool:
        if host is None:
            return False
        name, _ = split_host(host)
        return name in self.allowed_host_names or is_loopback(name)

    def _open_mode(self) -> bool:
        with self.database.session() as session:
            return not tokens.any_configured(session)

    def _cross_origin(self, scope: Scope) -> str | None:
        """Why a write comes from another origin's page, or None."""
        origin = _header(scope, b"origin")
        if origin is not None and origin.rstrip("/").lower() in self.allowed_origins:
            return None
        fetch_site = _header(scope, b"sec-fetch-site")
        if fetch_site is not None and fetch_site.strip().lower() not in SAME_ORIGIN_FETCH:
            return f"a {fetch_site.strip()} request (Sec-Fetch-Site)"
        if origin is None:
            return None
        parts = urlsplit(origin.strip())
        if origin.strip().lower() == "null" or not parts.hostname:
            return f"a page of origin {origin!r}"
        host = _header(scope, b"host") or ""
        default = DEFAULT_PORTS.get(parts.scheme.lower())
        try:
            origin_port = parts.port or default
        except ValueError:
            return f"a page of origin {origin!r}"
        host_name, host_port = split_host(host)
        # The scheme is not compared: one host and port cannot serve a page over both,
        # and behind a TLS proxy the request itself arrives over http.
        if (parts.hostname.lower(), origin_port) != (host_name, host_port or default):
            return f"a page of origin {origin!r}, not this service ({host!r})"
        return None

    async def __call__(self, scope: Scope, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        host = _header(scope, b"host")
        if (
            self.check_host
            and not self._host_allowed(host)
            and await anyio.to_thread.run_sync(self._open_mode)
        ):
            await _refuse(
                receive,
                send,
                400,
                f"Host {host!r} is not this service's address: in open mode (no token) "
                "only loopback names and GATE_ALLOWED_HOSTS are served",
            )
            return
        if scope["method"] not in SAFE_METHODS:
            why = self._cross_origin(scope)
            if why is not None:
                await _refuse(
                    receive,
                    send,
                    403,
                    f"cross-origin write refused: {why}; set GATE_ALLOWED_ORIGINS to allow "
                    "a page's origin",
                )
                return
            if not _form_path(scope["path"]) and _has_body(scope):
                content_type = _header(scope, b"content-type")
                media = (content_type or "").split(";")[0].strip().lower()
                if media != JSON_MEDIA_TYPE:
                    await _refuse(
                        receive,
                        send,
                        415,
                        f"Content-Type must be {JSON_MEDIA_TYPE}, got {content_type or 'none'!r}",
                    )
                    return
                charset = _charset(content_type or "")
                if charset is not None and charset not in UTF8_NAMES:
                    # the routes read every body as UTF-8: utf-16 text read so is garbage
                    await _refuse(
                        receive,
                        send,
                        415,
                        f"Content-Type charset must be utf-8 (JSON is sent as UTF-8), got "
                        f"{charset!r}",
                    )
                    return
        await self.app(scope, receive, send)


def _form_path(path: str) -> bool:
    return path in FORM_PATHS or FORM_PATH_PATTERN.fullmatch(path) is not None


#: The charset names a JSON body may declare (it is read as UTF-8 whatever it says).
UTF8_NAMES = frozenset({"utf-8", "utf8"})


def _charset(content_type: str) -> str | None:
    """The lower-case ``charset`` parameter of a Content-Type, without quotes, or None."""
    for parameter in content_type.split(";")[1:]:
        name, _, value = parameter.partition("=")
        if name.strip().lower() == "charset":
            return value.strip().strip('"').strip().lower()
    return None


async def _refuse(receive: Any, send: Any, status: int, detail: str) -> None:
    """Read (and drop) the request body, then answer ``{"detail": ...}``.

    As for the 413 (``limits``), a connection closed with unread upload bytes is reset
    and can destroy the answer before the client reads it.
    """
    drained = 0
    while drained <= DRAIN_BYTES:
        message = await receive()
        if message["type"] != "http.request":
            break
        drained += len(message.get("body", b""))
        if not message.get("more_body", False):
            break
    body = json.dumps({"detail": detail}).encode()
    await send(
        {
            "type": "http.response.start",
            "status": status,
            "headers": [
                (b"content-type", b"application/json"),
                (b"content-length", str(len(body)).encode()),
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})


_TOKEN = re.compile(tokens.TOKEN_PATTERN)
REDACTED = tokens.TOKEN_PREFIX + "[redacted]"


def _redact(value: Any) -> Any:
    return _TOKEN.sub(REDACTED, value) if isinstance(value, str) else value


def redacted(value: Any) -> Any:
    """``value`` (JSON-like) with every token-shaped text replaced, in keys and values:
    error bodies echo their input, and a token must never come back in one."""
    if isinstance(value, str):
        return _redact(value) if TOKEN_PREFIX_TEXT in value else value
    if isinstance(value, dict):
        return {redacted(k): redacted(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [redacted(v) for v in value]
    return value


TOKEN_PREFIX_TEXT = tokens.TOKEN_PREFIX


class RedactTokens(logging.Filter):
    """Replaces anything shaped like a gate token in a log record (message and args)."""

    def filter(self, record: logging.LogRecord) -> bool:
        record.msg = _redact(record.msg)
        if record.exc_info and not record.exc_text:
            # formatters print a set exc_text as it is, instead of formatting the traceback
            record.exc_text = logging.Formatter().formatException(record.exc_info)
        record.exc_text = _redact(record.exc_text)
        if isinstance(record.args, tuple):
            record.args = tuple(_redact(arg) for arg in record.args)
        elif isinstance(record.args, dict):
            record.args = {key: _redact(arg) for key, arg in record.args.items()}
        return True


def server_log_config() -> dict[str, Any]:
    """uvicorn's logging configuration with `RedactTokens` on every handler, the root
    logger's included (a dict, so each worker process installs it too)."""
    from uvicorn.config import LOGGING_CONFIG

    config = copy.deepcopy(LOGGING_CONFIG)
    config.setdefault("filters", {})["redact_tokens"] = {"()": RedactTokens}
    for handler in config["handlers"].values():
        handler.setdefault("filters", []).append("redact_tokens")
    # the gate's own loggers (warnings and errors) through the same filtered handler
    config["root"] = {"handlers": ["default"], "level": "WARNING"}
    return config
