"""Starting the service: database checks, loopback rule, and an in-process server for the demo."""

from __future__ import annotations

import ipaddress
import socket
import threading
import time
from types import TracebackType

import uvicorn

from .api.app import create_app
from .db import tokens
from .db.engine import Database
from .db.migrate import current_revision, head_revision, upgrade
from .errors import StartupRefused, Unmigrated
from .settings import Settings


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def prepare_database(settings: Settings, *, migrate: bool | None = None) -> Database:
    """Open the database; migrate the embedded default, refuse an unmigrated other one."""
    database = Database(settings.database_url, busy_timeout_ms=settings.sqlite_busy_timeout_ms)
    migrate = settings.is_embedded_default if migrate is None else migrate
    current, head = current_revision(database.engine), head_revision()
    if current != head:
        if not migrate:
            database.dispose()
            raise Unmigrated(
                f"the database {database.engine.url.render_as_string(hide_password=True)} is at "
                f"schema revision {current or 'none (empty)'}, not {head}: run `gate db upgrade` "
                "first"
            )
        upgrade(database.engine)
    return database


def check_binding(database: Database, host: str) -> bool:
    """Return True in open mode (no tokens). Open mode may only bind to loopback."""
    with database.session() as session:
        open_mode = not tokens.any_configured(session)
    if open_mode and not is_loopback(host):
        raise StartupRefused(
            f"no API token exists, so the service would be open to anyone: refusing to bind "
            f"{host}. Create one with `gate token create --role admin`, or bind 127.0.0.1"
        )
    return open_mode


def listening_socket(host: str, port: int) -> socket.socket:
    """A TCP socket bound to ``host:port`` and listening; port 0 picks a free one.

    Binding here, not in uvicorn, lets the caller learn the real port before serving.
    Raises ``OSError`` (e.g. the address is in use) with the socket closed.
    """
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((host, port))
        sock.listen(2048)  # uvicorn's default backlog
    except BaseException:
        sock.close()
        raise
    return sock


def socket_url(sock: socket.socket) -> str:
    """``http://HOST:PORT`` of a bound socket (IPv6 hosts in brackets)."""
    host, port = sock.getsockname()[:2]
    return f"http://[{host}]:{port}" if sock.family == socket.AF_INET6 else f"http://{host}:{port}"


class BackgroundServer:
    """A real uvicorn server on a loopback port, in a thread of this process."""

    def __init__(self, settings: Settings, database: Database, host: str = "127.0.0.1") -> None:
        self._socket = listening_socket(host, 0)
        self.port: int = self._socket.getsockname()[1]
        self.url = socket_url(self._socket)
        config = uvicorn.Config(
            create_app(settings, database), host=host, port=self.port, log_level="warning"
        )
        self._server = uvicorn.Server(config)
        self._thread = threading.Thread(
            target=self._server.run, kwargs={"sockets": [self._socket]}, daemon=True
        )

    def __enter__(self) -> BackgroundServer:
        self._thread.start()
        deadline = time.monotonic() + 30
        while not self._server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                self._stop()
                raise StartupRefused(f"the service did not start on {self.url}")
            time.sleep(0.02)
        return self

    def __exit__(
        self, _t: type[BaseException] | None, _e: BaseException | None, _tb: TracebackType | None
    ) -> None:
        self._stop()

    def _stop(self) -> None:
        self._server.should_exit = True
        if self._thread.is_alive():
            self._thread.join(timeout=10)
        self._socket.close()  # uvicorn closes it on shutdown; not if it never started
