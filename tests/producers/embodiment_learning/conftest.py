"""Menagerie models and JAX for the learning tests.

Like ``tests/producers/embodiment/conftest.py``: ``MENAGERIE_ROOT`` defaults to
``../shared/menagerie`` beside the repository when that folder exists (exported
by the session fixture ``menagerie_root``). Without MuJoCo or JAX these modules
cannot be imported, so they are not collected.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

if any(importlib.util.find_spec(m) is None for m in ("mujoco", "jax", "optax")):
    collect_ignore_glob = ["test_*.py"]


@pytest.fixture(autouse=True)
def _models_from_menagerie_root(menagerie_root: Path | None) -> None:
    """Every test here loads models through MENAGERIE_ROOT."""
