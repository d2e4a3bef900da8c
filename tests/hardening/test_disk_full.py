"""Issue 24, D6 and item 4: a real ``gate serve`` whose SQLite file lies on a small tmpfs
that the test fills up (made and removed by the test; it needs root, else it skips).

With the disk full every write is a JSON 503 with Retry-After (it was a plain-text 500
and a reset), ``/healthz`` reports the fault (it said "ok"), reads still answer, nothing
is half-stored (the rows are exactly the acknowledged batches, ``PRAGMA
integrity_check`` is ok), and once space is freed the same batch is stored.
"""

from __future__ import annotations

import os
import shutil
import sqlite3
import subprocess
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from tests.utils.factories import PAIRWISE
from tests.utils.load import batch_rows
from tests.utils.server import start_server

EXP = PAIRWISE["name"]
MOUNT_SIZE = "24m"


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator[Path]:
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root")
    where = tmp_path / "disk"
    where.mkdir()
    made = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={MOUNT_SIZE}", "tmpfs", str(where)],
        capture_output=True,
        text=True,
    )
    if made.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {made.stderr.strip()}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=False)


def _fill(folder: Path) -> Path:
    """A file that takes every free byte of ``folder``'s file system."""
    filler = folder / "filler"
    fd = os.open(filler, os.O_WRONLY | os.O_CREAT, 0o600)
    try:
        for size in (1 << 16, 512, 1):
            block = b"\0" * size
            try:
                while True:
                    os.write(fd, block)
            except OSError:
                pass
    finally:
        os.close(fd)
    return filler


def test_disk_full_is_a_503_and_nothing_is_half_stored(small_disk: Path) -> None:
    path = small_disk / "gate.db"
    url = f"sqlite:///{path}"
    database = Database(url)
    upgrade(database.engine)
    database.dispose()
    with start_server(url, small_disk.parent / "server.log") as server:
        client = httpx.Client(base_url=server.url, timeout=60)
        assert client.post("/experiments", json=PAIRWISE).status_code == 201
        acknowledged = 0
        first = client.post(
            f"/experiments/{EXP}/results", json={"rows": batch_rows("a-", 0, 500, "a")}
        )
        assert first.status_code == 200
        acknowledged += 500
        filler = _fill(small_disk)
        refused = None
        for n in range(40):  # the WAL's free pages may take a batch or two first
            answer = client.post(
                f"/experiments/{EXP}/results",
                json={"rows": batch_rows(f"b{n}-", 0, 2_000, f"b{n}")},
            )
            if answer.status_code == 200:
                acknowledged += 2_000
                continue
            refused = (n, answer)
            break
        assert refused is not None, "no write failed on a full disk"
        n, answer = refused
        assert answer.status_code == 503, answer.text
        assert answer.headers["content-type"] == "application/json"
        assert answer.headers["retry-after"].isdigit()
        assert "disk" in answer.json()["detail"] and "full" in answer.json()["detail"]
        health = client.get("/healthz")
        assert health.status_code == 503
        assert "disk is full" in health.json()["detail"]
        # reads still answer, and hold exactly the acknowledged batches
        info = client.get(f"/experiments/{EXP}")
        assert info.status_code == 200 and info.json()["n_rows"] == acknowledged

        filler.unlink()
        again = client.post(
            f"/experiments/{EXP}/results",
            json={"rows": batch_rows(f"b{n}-", 0, 2_000, f"b{n}")},
        )
        assert again.json() == {"inserted": 2_000, "duplicates": 0}
        acknowledged += 2_000
        assert client.get("/healthz").status_code == 200
        client.close()
    with sqlite3.connect(path) as raw:
        assert raw.execute("PRAGMA integrity_check").fetchone() == ("ok",)
        assert raw.execute("SELECT count(*) FROM results").fetchone() == (acknowledged,)
