"""Engines and sessions: SQLite (WAL, busy timeout, foreign keys) or PostgreSQL."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import make_url
from sqlalchemy.orm import Session, sessionmaker

if TYPE_CHECKING:
    from ..settings import Settings

#: Execution option that makes a SQLite transaction take the write lock at BEGIN,
#: so two writers never deadlock upgrading a read lock ("database is locked").
WRITE = {"gate_write": True}


def _sqlite_events(engine: Engine, busy_timeout_ms: int) -> None:
    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_connection: Any, _record: Any) -> None:
        # Take over transaction control from pysqlite so BEGIN is ours to emit.
        dbapi_connection.isolation_level = None
        cursor = dbapi_connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute(f"PRAGMA busy_timeout={int(busy_timeout_ms)}")
        cursor.execute("PRAGMA foreign_keys=ON")
        # WAL + FULL: a transaction acknowledged to a client survives a crash of the process
        # and of the machine.
        cursor.execute("PRAGMA synchronous=FULL")
        cursor.close()

    @event.listens_for(engine, "begin")
    def _on_begin(connection: Any) -> None:
        immediate = connection.get_execution_options().get("gate_write", False)
        connection.exec_driver_sql("BEGIN IMMEDIATE" if immediate else "BEGIN")


def pool_sizes(max_connections: int) -> dict[str, int]:
    """A pool that never holds more than ``max_connections``: up to 8 kept open, the
    rest opened under load and closed again (SQLAlchemy's ``max_overflow``)."""
    kept = min(8, max_connections)
    return {"pool_size": kept, "max_overflow": max_connections - kept}


def make_engine(url: str, *, busy_timeout_ms: int = 60_000, max_connections: int = 40) -> Engine:
    """An engine whose pool holds at most ``max_connections`` connections.

    The default (40) matches the thread pool FastAPI runs sync routes on, so no request
    thread waits for a connection; several worker processes share a budget instead (see
    ``Settings.connections_per_worker``), so N workers never exceed the server's limit.
    """
    parsed = make_url(url)
    sizes = pool_sizes(max_connections)
    if parsed.get_backend_name() == "sqlite":
        engine = create_engine(
            url,
            connect_args={
                "timeout": busy_timeout_ms / 1000,
                "check_same_thread": False,
                # prepared statements kept per connection (pysqlite's default is 128): the
                # ingest's multi-row inserts are a few large statements each costing more
                # to prepare than to run (``db.results._values_sql``), and must stay cached
                "cached_statements": 512,
            },
            **sizes,
        )
        _sqlite_events(engine, busy_timeout_ms)
        return engine
    if parsed.get_backend_name() == "postgresql" and parsed.get_driver_name() in ("", "psycopg2"):
        # psycopg 3 is the driver we ship; plain postgresql:// URLs mean it.
        parsed = parsed.set(drivername="postgresql+psycopg")
    return create_engine(parsed, pool_pre_ping=True, pool_timeout=60, **sizes)


class Database:
    """An engine and its session factory."""

    def __init__(self, url: str, *, busy_timeout_ms: int = 60_000, max_connections: int = 40) -> None:
        self.url = url
        self.engine = make_engine(
            url, busy_timeout_ms=busy_timeout_ms, max_connections=max_connections
        )
        self.sessions = sessionmaker(self.engine, expire_on_commit=False)

    @classmethod
    def from_settings(cls, settings: Settings) -> Database:
        """The database ``settings`` name, with this worker's share of the connections."""
        return cls(
            settings.database_url,
            busy_timeout_ms=settings.sqlite_busy_timeout_ms,
            max_connections=settings.connections_per_worker,
        )

    @property
    def is_sqlite(self) -> bool:
        return self.engine.dialect.name == "sqlite"

    def session(self) -> Session:
        return self.sessions()

    def dispose(self) -> None:
        self.engine.dispose()


def begin_write(session: Session) -> None:
    """Start the session's transaction as a writer (BEGIN IMMEDIATE on SQLite).

    A read transaction already open on the session is ended first: upgrading a SQLite
    read lock to a write lock is what fails with "database is locked" under contention.
    Store functions call this before they read anything they will decide a write on.
    """
    if session.in_transaction():
        session.rollback()
    session.connection(execution_options=WRITE)
