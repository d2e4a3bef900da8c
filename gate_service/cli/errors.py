"""The command line's one error type: a message for the user and the exit status."""

from __future__ import annotations

from pathlib import Path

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


def utf8_text(raw: bytes, path: Path, what: str) -> str:
    """``raw`` read from ``path`` as UTF-8 (a leading BOM dropped), else a CommandError
    naming the first bad byte and its offset; ``what`` is e.g. "the claim file is"."""
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise CommandError(
            f"{path}: {what + ' ' if what else ''}not UTF-8 text (byte 0x{raw[exc.start]:02x} "
            f"at offset {exc.start}); save {'it' if what else 'the file'} as UTF-8"
        ) from None
