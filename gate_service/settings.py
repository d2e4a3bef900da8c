"""One settings object, read from ``GATE_*`` environment variables."""

from __future__ import annotations

from functools import lru_cache
from typing import Annotated, Any

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

DEFAULT_DATABASE_URL = "sqlite:///./gate.db"

#: A comma-separated list in the environment (``GATE_ALLOWED_HOSTS=a.example,b.example``).
CommaList = Annotated[list[str], NoDecode]


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="GATE_", extra="ignore")

    #: SQLAlchemy URL; SQLite file by default, ``postgresql+psycopg://...`` at scale.
    database_url: str = DEFAULT_DATABASE_URL
    #: Largest accepted request body, in bytes (larger is 413).
    max_body_bytes: int = Field(default=32 * 1024 * 1024, gt=0)
    #: Seconds a request's whole body may take to arrive (408 and the connection closed
    #: after): a client trickling bytes cannot hold a connection open for ever.
    body_timeout_s: float = Field(default=120.0, gt=0, le=86_400)
    #: How long SQLite waits for a lock before failing, in milliseconds.
    sqlite_busy_timeout_ms: int = Field(default=60_000, gt=0)
    #: Worker processes that evaluate claims at once (per server process).
    claim_workers: int = Field(default=2, ge=1, le=64)
    #: Claims that may wait for a worker; one more is answered 503 with Retry-After.
    claim_queue: int = Field(default=64, ge=0, le=10_000)
    #: Seconds one evaluation may run: a claim estimated above it is refused (422), one
    #: that runs past it is stopped and answered ``inconclusive`` (never stored).
    claim_time_limit_s: float = Field(default=300.0, gt=0, le=86_400)
    #: The most database connections the whole service holds, shared out between its
    #: worker processes (``gate serve --workers N``): keep it under the server's
    #: ``max_connections`` (PostgreSQL's default is 100).
    db_max_connections: int = Field(default=40, ge=1)
    #: How many server processes share the database; ``gate serve --workers`` sets it.
    workers: int = Field(default=1, ge=1)
    #: The address ``gate serve`` bound (it sets this); in open mode a request's ``Host``
    #: must name it or loopback, which stops DNS rebinding. None: no Host check.
    bind_host: str | None = None
    #: More ``Host`` names accepted in open mode (e.g. a local reverse proxy's name).
    allowed_hosts: CommaList = Field(default_factory=list)
    #: Origins (``https://dash.example``) whose pages may write cross-origin; they also get
    #: CORS headers. Empty (the default): no CORS, and every cross-origin write is 403.
    allowed_origins: CommaList = Field(default_factory=list)
    #: The service that client commands (``gate produce | import | check``) talk to.
    url: str | None = None
    #: The bearer token client commands send (``GATE_TOKEN``); none runs unauthenticated.
    token: str | None = None

    @field_validator("allowed_hosts", "allowed_origins", mode="before")
    @classmethod
    def _split_commas(cls, value: Any) -> Any:
        if isinstance(value, str):
            return [part.strip() for part in value.split(",") if part.strip()]
        return value

    @property
    def is_embedded_default(self) -> bool:
        return self.database_url == DEFAULT_DATABASE_URL

    @property
    def connections_per_worker(self) -> int:
        """This process's share of `db_max_connections` (at least 2)."""
        return max(2, self.db_max_connections // self.workers)


@lru_cache
def get_settings() -> Settings:
    return Settings()
