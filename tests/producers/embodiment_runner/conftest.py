"""The embodiment producer through the runner and a real server (models from MENAGERIE_ROOT)."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(autouse=True)
def _models_from_menagerie_root(menagerie_root: Path | None) -> None:
    """The ``gate produce`` children inherit MENAGERIE_ROOT from this process."""


@pytest.fixture
def db_url(sqlite_url: str) -> str:
    return sqlite_url
