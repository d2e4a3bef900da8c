"""The command line's one error type: a message for the user and the exit status."""

from __future__ import annotations

#: The documented status of every error (DESIGN §11): a bad file, connection or spec.
EXIT_ERROR = 2


class CommandError(Exception):
    """A user-facing failure: ``main`` prints ``gate: error: <message>`` and exits ``status``."""

    def __init__(self, message: str, status: int = EXIT_ERROR) -> None:
        super().__init__(message)
        self.message = message
        self.status = status

    def __str__(self) -> str:
        return self.message
