"""Waiting with a deadline, and ``gate serve`` as a real child process on a port it picks.

The child binds port 0 and reports the port it got on stderr (``gate: listening on
http://HOST:PORT``); nothing here guesses a free port first, so two servers can never
race for one. Every wait has a deadline and names what it waited for.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import IO, TypeVar

import httpx

from tests.utils.paths import REPO, menagerie_root

T = TypeVar("T")

LISTENING = re.compile(r"^gate: listening on (http://\S+:(\d+))$")


class WaitTimeout(AssertionError):
    """A :func:`wait_until` deadline passed; the message says what was awaited."""


def wait_until(
    predicate: Callable[[], T],
    timeout: float,
    *,
    interval: float = 0.05,
    message: str,
    ignore: tuple[type[Exception], ...] = (),
) -> T:
    """Call ``predicate`` every ``interval`` seconds until it returns something truthy.

    Returns that value. Raises :class:`WaitTimeout` (an AssertionError) naming
    ``message``, the timeout and the last value seen once ``timeout`` seconds have
    passed. Exceptions of the types in ``ignore`` count as "not yet" (e.g. a server
    that is still starting); the last one is reported on timeout.
    """
    deadline = time.monotonic() + timeout
    last: object = None
    while True:
        try:
            value = predicate()
        except ignore as error:
            last = error
        else:
            if value:
                return value
            last = value
        if time.monotonic() >= deadline:
            raise WaitTimeout(f"timed out after {timeout:g} s waiting for {message} (last: {last!r})")
        time.sleep(interval)


def gate_env(database_url: str, **extra: str) -> dict[str, str]:
    """The environment of a ``gate`` child: this one, the database, and the robot models."""
    env = dict(os.environ)
    env["GATE_DATABASE_URL"] = database_url
    root = menagerie_root()
    if root is not None:
        env.setdefault("MENAGERIE_ROOT", str(root))
    env.update(extra)
    return env


class _StderrPump(threading.Thread):
    """Copies a child's stderr into its log, line by line, and notes the listening line.

    It runs until the child closes stderr, so the child never blocks on a full pipe.
    """

    def __init__(self, stream: IO[bytes], log: Path) -> None:
        super().__init__(name=f"stderr pump {log.name}", daemon=True)
        self._stream = stream
        self._log = log
        self.url: str | None = None
        self.closed = False

    def run(self) -> None:
        with self._stream, self._log.open("ab") as out:
            for raw in iter(self._stream.readline, b""):
                out.write(raw)
                out.flush()
                if self.url is None:
                    found = LISTENING.match(raw.decode(errors="replace").strip())
                    if found:
                        self.url = found.group(1)
        self.closed = True


@dataclass
class LiveServer:
    """A running ``gate serve`` child; ``log`` holds its stdout and stderr."""

    url: str
    process: subprocess.Popen[bytes]
    database_url: str
    log: Path
    _pump: _StderrPump = field(repr=False)

    def client(self, token: str | None = None) -> httpx.Client:
        headers = {"authorization": f"Bearer {token}"} if token else {}
        return httpx.Client(base_url=self.url, headers=headers, timeout=60)

    def kill(self) -> None:
        """SIGKILL, as a crash would."""
        self.process.kill()
        self.process.wait(timeout=30)
        self._pump.join(timeout=10)

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=30)
        self._pump.join(timeout=10)

    def __enter__(self) -> LiveServer:
        return self

    def __exit__(
        self, _t: type[BaseException] | None, _e: BaseException | None, _tb: TracebackType | None
    ) -> None:
        self.stop()


def start_server(
    database_url: str,
    log: Path,
    *,
    host: str = "127.0.0.1",
    timeout: float = 60,
    log_level: str = "warning",
    args: tuple[str, ...] = (),
    **env: str,
) -> LiveServer:
    """``gate serve --port 0`` as a real process; returns once it reported its port and
    answers ``/healthz``. ``env`` adds variables to the child's environment, ``args``
    options to the command (e.g. ``("--workers", "2")``)."""
    command = [sys.executable, "-m", "gate_service.cli", "serve", "--host", host, "--port", "0"]
    with log.open("ab") as stdout:
        process = subprocess.Popen(
            [*command, "--log-level", log_level, *args],
            env=gate_env(database_url, **env),
            stdout=stdout,
            stderr=subprocess.PIPE,
            cwd=REPO,
        )
    assert process.stderr is not None
    pump = _StderrPump(process.stderr, log)
    pump.start()
    server = LiveServer("", process, database_url, log, pump)
    try:
        wait_until(
            lambda: pump.url is not None or pump.closed or process.poll() is not None,
            timeout,
            interval=0.02,
            message="gate serve to print 'gate: listening on http://HOST:PORT'",
        )
        if pump.url is None:
            server.stop()
            raise AssertionError(
                f"gate serve exited ({process.poll()}) without reporting its port:\n"
                f"{log.read_text(errors='replace')}"
            )
        server.url = pump.url
        wait_until(
            lambda: httpx.get(f"{server.url}/healthz", timeout=5).status_code == 200,
            timeout,
            message=f"{server.url}/healthz to answer 200",
            ignore=(httpx.TransportError,),
        )
    except WaitTimeout as error:
        server.kill()
        raise WaitTimeout(f"{error}\n--- {log} ---\n{log.read_text(errors='replace')}") from None
    return server
