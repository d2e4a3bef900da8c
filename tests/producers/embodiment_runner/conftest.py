"""The embodiment producer through the runner and a real server (models from MENAGERIE_ROOT)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

LOCAL_MENAGERIE = Path(__file__).resolve().parents[4] / "shared" / "menagerie"
if not os.environ.get("MENAGERIE_ROOT") and LOCAL_MENAGERIE.is_dir():
    os.environ["MENAGERIE_ROOT"] = str(LOCAL_MENAGERIE)


@pytest.fixture
def db_url(sqlite_url: str) -> str:
    return sqlite_url
