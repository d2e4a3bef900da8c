"""What the commands share: the settings, ``--url`` / ``--token``, and connecting to a service."""

from __future__ import annotations

import argparse

import httpx
from pydantic import ValidationError

from producers.client import GateClient

from ..settings import Settings
from .errors import CommandError


def load_settings() -> Settings:
    """The ``GATE_*`` settings of this invocation; a bad value is one line naming its variable."""
    try:
        return Settings()
    except ValidationError as exc:
        first = exc.errors()[0]
        name = "GATE_" + str(first["loc"][0]).upper() if first["loc"] else "GATE_*"
        raise CommandError(f"{name}: {first['msg']}") from exc


def add_connection_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--url", default=None, help="the service (default: $GATE_URL)")
    parser.add_argument("--token", default=None, help="bearer token (default: $GATE_TOKEN)")


def connect(args: argparse.Namespace, *, retries: int = 5) -> GateClient:
    """A client for ``--url`` (else ``GATE_URL``) with ``--token`` (else ``GATE_TOKEN``)."""
    settings = load_settings()
    url = args.url if args.url is not None else settings.url
    token = args.token if args.token is not None else settings.token
    if not url:
        raise CommandError("no service URL: pass --url or set GATE_URL")
    try:
        client = GateClient(url, token, retries=retries)
        client._http.build_request("GET", "/healthz")  # a URL httpx cannot use fails here
    except (httpx.InvalidURL, httpx.UnsupportedProtocol, ValueError) as exc:
        raise CommandError(f"--url {url!r} is not a usable URL: {exc}") from exc
    return client
