"""Domain errors raised by the store and the claim evaluator; one handler maps them to HTTP."""

from __future__ import annotations

from typing import Any


class GateError(Exception):
    status_code = 500

    def __init__(self, detail: Any) -> None:
        super().__init__(detail if isinstance(detail, str) else repr(detail))
        self.detail = detail


class NotFound(GateError):
    status_code = 404


class Conflict(GateError):
    status_code = 409


class Invalid(GateError):
    """Semantically invalid input; ``detail`` is a message or a list of located errors."""

    status_code = 422


class TooLarge(GateError):
    status_code = 413


class Unmigrated(GateError):
    """The database schema is not at the migrations' head."""

    status_code = 503


class StartupRefused(GateError):
    """The service will not start as asked (e.g. open mode on a non-loopback address)."""

    status_code = 503
