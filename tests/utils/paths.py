"""Where the tests find the repository and the robot models (pure look-ups, no side effects)."""

from __future__ import annotations

import os
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
LOCAL_MENAGERIE = REPO.parent / "shared" / "menagerie"


def menagerie_root() -> Path | None:
    """The Menagerie copy the tests should use, or None where there is none.

    ``MENAGERIE_ROOT`` when set (``.ci/run`` sets it), else ``../shared/menagerie``
    beside the checkout when that folder exists. Reads the environment, never writes it.
    """
    configured = os.environ.get("MENAGERIE_ROOT")
    if configured:
        return Path(configured)
    return LOCAL_MENAGERIE if LOCAL_MENAGERIE.is_dir() else None
