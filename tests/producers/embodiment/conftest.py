"""Menagerie models for the embodiment tests.

CI sets ``MENAGERIE_ROOT``; here it defaults to ``../shared/menagerie`` beside
the repository when that folder exists (the session fixture ``menagerie_root``
exports it while these tests run). The model tests skip only when there is no
local copy and the models cannot be downloaded; with a copy, a load failure is
a test failure.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from tests.utils.paths import menagerie_root as find_menagerie_root

if find_menagerie_root() is None and importlib.util.find_spec("mujoco") is None:
    # Without MuJoCo these modules cannot even be imported.
    collect_ignore_glob = ["test_*.py"]


@pytest.fixture(autouse=True)
def _models_from_menagerie_root(menagerie_root: Path | None) -> None:
    """Every test here loads models the way the package does: through MENAGERIE_ROOT."""


@pytest.fixture(scope="session")
def menagerie(menagerie_root: Path | None) -> None:
    """Skip when models cannot be had: no local copy and no download."""
    if menagerie_root is not None:
        return
    from producers.embodiment.sim.robots import load_model

    try:
        load_model("ur5e")
    except Exception as error:  # noqa: BLE001 - any failure to fetch means no models here
        pytest.skip(f"MENAGERIE_ROOT is unset and Menagerie models cannot be loaded: {error}")
