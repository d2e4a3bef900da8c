"""Starting the service: database checks, loopback rule, and an in-process server for the demo."""

from __future__ import annotations

import gc
import socket
import threading
import time
from pathlib import Path
from types import TracebackType

import uvicorn
from sqlalchemy.engine import make_url

from .api.app import create_app
from .api.security import is_loopback, server_log_config
from .db import tokens
from .db.engine import Database
from .db.migrate import current_revision, head_revision, upgrade
from .errors import StartupRefused, Unmigrated
from .settings import Settings

#: The cyclic collector's thresholds in a ``gate serve`` process (CPython's are 700, 10, 10).
#: A request allocates thousands of short-lived containers (an ingest batch of 1,000 rows
#: about 7,000 tuples), which reference counting frees when it ends; at 700 CPython ran
#: about one young collection a batch, traversing the batch's live rows, and every ~100
#: batches a full collection of the whole heap (~190,000 objects). Measured in a
#: ``gate serve`` process after warm-up, 100 batches of benchmarks/ingest.py's rows: 95
#: young, 8 middle and 1 full collection, 110-207 ms in all (1-2 ms a batch) at 700, 10,
#: 10; none at these (a request under 10,000 live containers triggers nothing). Cyclic
#: garbage is still collected, in larger, rarer passes.
SERVER_GC_THRESHOLDS = (10_000, 50, 100)


def tune_gc() -> None:
    """Set `SERVER_GC_THRESHOLDS` for this process (a serving process only: the library
    and the in-process servers of ``gate demo`` and the tests leave their host's alone)."""
    gc.set_threshold(*SERVER_GC_THRESHOLDS)


def new_sqlite_file(url: str) -> Path | None:
    """The file of a SQLite URL that does not exist yet (None for any other database).

    ``gate serve`` migrates such a file as it migrates the embedded default, and removes
    it again if the start is refused (`discard_sqlite_file`), so a refusal leaves nothing.
    """
    parsed = make_url(url)
    if parsed.get_backend_name() != "sqlite" or parsed.database in (None, "", ":memory:"):
        return None
    path = Path(parsed.database)
    return None if path.exists() else path


def discard_sqlite_file(path: Path) -> None:
    """Remove a SQLite file this start created, and its WAL and shared-memory files."""
    for suffix in ("", "-wal", "-shm", "-journal"):
        Path(f"{path}{suffix}").unlink(missing_ok=True)


def _is_empty(database: Database) -> bool:
    """A SQLite file with no tables at all (e.g. zero bytes): nothing to lose by migrating."""
    if not database.is_sqlite:
        return False
    with database.engine.connect() as conn:
        return not conn.exec_driver_sql("SELECT count(*) FROM sqlite_master").scalar()


def prepare_database(settings: Settings, *, migrate: bool | None = None) -> Database:
    """Open the database and bring it to the newest schema, or refuse.

    Migrated here: the embedded default, and any SQLite file that is new or empty. Any
    other database below the head (an older gate SQLite file, PostgreSQL) needs
    ``gate db upgrade`` first: upgrading someone's data is their decision. A refused
    new SQLite file is removed again.
    """
    created = new_sqlite_file(settings.database_url)
    database = Database.from_settings(settings)
    try:
        current, head = current_revision(database.engine), head_revision()
        if current != head:
            if migrate is None:
                migrate = (
                    settings.is_embedded_default
                    or created is not None
                    or (current is None and _is_empty(database))
                )
            if not migrate:
                raise Unmigrated(
                    f"the database {database.engine.url.render_as_string(hide_password=True)} "
                    f"is at schema revision {current or 'none (empty)'}, not {head}: run "
                    "`gate db upgrade` first"
                )
            upgrade(database.engine)
    except BaseException:
        database.dispose()
        if created is not None:
            discard_sqlite_file(created)
        raise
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
    # proto named: asyncio sets TCP_NODELAY only on sockets whose proto is IPPROTO_TCP, and
    # without it every response waited ~40 ms for a delayed ACK (Nagle) before its body
    sock = socket.socket(family, socket.SOCK_STREAM, socket.IPPROTO_TCP)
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


def start_evaluation_workers(settings: Settings) -> None:
    """Start the evaluation workers of an app with `settings` now, in a background thread,
    rather than on its first claim (`EvaluationPool.start`): for a caller that knows
    claims are coming and has other work meanwhile (`gate demo` while it loads data)."""
    from .api.evaluating import settings_pool

    settings_pool(settings).start()


class BackgroundServer:
    """A real uvicorn server on a loopback port, in a thread of this process."""

    def __init__(self, settings: Settings, database: Database, host: str = "127.0.0.1") -> None:
        self._socket = listening_socket(host, 0)
        self.port: int = self._socket.getsockname()[1]
        self.url = socket_url(self._socket)
        settings = settings.model_copy(update={"bind_host": host})
        config = uvicorn.Config(
            create_app(settings, database),
            host=host,
            port=self.port,
            log_level="warning",
            log_config=server_log_config(),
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
