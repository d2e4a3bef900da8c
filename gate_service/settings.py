"""One settings object, read from ``GATE_*`` environment variables."""

from __future__ import annotations

from functools import lru_cache

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

DEFAULT_DATABASE_URL = "sqlite:///./gate.db"


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="GATE_", extra="ignore")

    #: SQLAlchemy URL; SQLite file by default, ``postgresql+psycopg://...`` at scale.
    database_url: str = DEFAULT_DATABASE_URL
    #: Largest accepted request body, in bytes (larger is 413).
    max_body_bytes: int = Field(default=32 * 1024 * 1024, gt=0)
    #: How long SQLite waits for a lock before failing, in milliseconds.
    sqlite_busy_timeout_ms: int = Field(default=60_000, gt=0)
    #: The service that client commands (``gate produce | import | check``) talk to.
    url: str | None = None
    #: The bearer token client commands send (``GATE_TOKEN``); none runs unauthenticated.
    token: str | None = None

    @property
    def is_embedded_default(self) -> bool:
        return self.database_url == DEFAULT_DATABASE_URL


@lru_cache
def get_settings() -> Settings:
    return Settings()
