import pytest


@pytest.fixture
def db_url(sqlite_url: str) -> str:
    """Producer tests exercise the runner, not the database: SQLite is enough here."""
    return sqlite_url
