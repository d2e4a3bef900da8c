"""Menagerie models and JAX for the learning tests.

Like ``tests/producers/embodiment/conftest.py``: ``MENAGERIE_ROOT`` defaults to
``../shared/menagerie`` beside the repository when that folder exists. Without
MuJoCo or JAX these modules cannot be imported, so they are not collected.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
LOCAL_MENAGERIE = REPO.parent / "shared" / "menagerie"

if not os.environ.get("MENAGERIE_ROOT") and LOCAL_MENAGERIE.is_dir():
    os.environ["MENAGERIE_ROOT"] = str(LOCAL_MENAGERIE)

if any(importlib.util.find_spec(m) is None for m in ("mujoco", "jax", "optax")):
    collect_ignore_glob = ["test_*.py"]
