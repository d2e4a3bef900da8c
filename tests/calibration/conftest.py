"""The calibration tests simulate hundreds of datasets each (tens of seconds per file):
they are marked ``slow``, so the everyday loop (``pytest -m "not slow"``) leaves them to
CI, which runs every test."""

from __future__ import annotations

from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if item.path.is_relative_to(HERE):
            item.add_marker(pytest.mark.slow)
