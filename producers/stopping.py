"""Stopping a run cleanly on SIGINT (Ctrl-C) or SIGTERM.

The first signal only sets a flag: the executor stops handing out items, the runner
posts the rows of every finished item and returns a summary saying the run was
interrupted (``gate produce`` then exits 128 + the signal's number, the shell's
convention: 130 for SIGINT, 143 for SIGTERM). A second signal abandons that posting
at once (KeyboardInterrupt); the rows of whole items already posted stay stored either
way, and running the plan again resumes from them.
"""

from __future__ import annotations

import signal
import sys
import threading
from types import FrameType, TracebackType
from typing import Any, TextIO

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopOnSignals:
    """Within ``with``, SIGINT and SIGTERM set ``event`` (handlers need the main thread;
    elsewhere this does nothing and ``event`` can still be set by the caller)."""

    def __init__(self, event: threading.Event, *, stream: TextIO | None = None) -> None:
        self.event = event
        self.stream = stream
        self.signum: int | None = None
        self._previous: dict[int, Any] = {}

    @property
    def signal_name(self) -> str | None:
        return None if self.signum is None else signal.Signals(self.signum).name

    def _handle(self, signum: int, _frame: FrameType | None) -> None:
        if self.event.is_set():
            raise KeyboardInterrupt  # the second signal: do not wait for the posting
        self.signum = signum
        self.event.set()
        stream = self.stream or sys.stderr
        stream.write(
            f"\n{signal.Signals(signum).name}: stopping; posting the rows of finished items "
            "(a second signal abandons them)\n"
        )
        stream.flush()

    def install(self) -> None:
        """(Re)install the handlers: a library that set its own (Ray does) is overridden."""
        if threading.current_thread() is not threading.main_thread():
            return
        for signum in STOP_SIGNALS:
            previous = signal.signal(signum, self._handle)
            self._previous.setdefault(signum, previous)

    def __enter__(self) -> StopOnSignals:
        self.install()
        return self

    def __exit__(
        self,
        _type: type[BaseException] | None,
        _value: BaseException | None,
        _traceback: TracebackType | None,
    ) -> None:
        for signum, previous in self._previous.items():
            signal.signal(signum, signal.SIG_DFL if previous is None else previous)
        self._previous.clear()
