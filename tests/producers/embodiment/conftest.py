"""Menagerie models for the embodiment tests.

CI sets ``MENAGERIE_ROOT``; here it defaults to ``../shared/menagerie`` beside
the repository when that folder exists. The model tests skip only when the
variable is unset and the models cannot be loaded (no local copy, no
download); with the variable set, a load failure is a test failure.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
LOCAL_MENAGERIE = REPO.parent / "shared" / "menagerie"

if not os.environ.get("MENAGERIE_ROOT") and LOCAL_MENAGERIE.is_dir():
    os.environ["MENAGERIE_ROOT"] = str(LOCAL_MENAGERIE)

ROOT_SET = bool(os.environ.get("MENAGERIE_ROOT"))

if not ROOT_SET and importlib.util.find_spec("mujoco") is None:
    # Without MuJoCo these modules cannot even be imported.
    collect_ignore_glob = ["test_*.py"]


@pytest.fixture(scope="session")
def menagerie() -> None:
    """Skip when models cannot be had and ``MENAGERIE_ROOT`` is unset."""
    if ROOT_SET:
        return
    from producers.embodiment.robots import load_model

    try:
        load_model("ur5e")
    except Exception as error:  # noqa: BLE001 - any failure to fetch means no models here
        pytest.skip(f"MENAGERIE_ROOT is unset and Menagerie models cannot be loaded: {error}")
