"""``gate serve --start-workers``: the claim evaluation workers start with the server, so
a persistent server's first claims do not wait for the workers' imports (issue 28 #4)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from tests.utils.paths import REPO
from tests.utils.server import gate_env, start_server, wait_until


def children(pid: int) -> set[int]:
    """The child processes of ``pid``, whichever of its threads started them."""
    found: set[int] = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text().split()
        found.update(int(p) for p in text)
    return found


def test_the_workers_are_running_before_any_claim(sqlite_url: str, tmp_path: Path) -> None:
    with start_server(sqlite_url, tmp_path / "serve.log", args=("--start-workers",)) as server:
        # the pool's two workers (and the resource tracker) with no claim posted
        wait_until(lambda: len(children(server.process.pid)) >= 2, 60, message="workers")
        with server.client() as client:
            assert client.get("/healthz").status_code == 200


def test_without_the_flag_no_worker_starts_before_a_claim(
    sqlite_url: str, tmp_path: Path
) -> None:
    with start_server(sqlite_url, tmp_path / "serve.log") as server:
        assert children(server.process.pid) == set()


def test_start_workers_with_several_server_processes_is_refused(
    sqlite_url: str, tmp_path: Path
) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "serve", "--port", "0", "--workers", "2",
         "--start-workers"],
        env=gate_env("postgresql://nobody@127.0.0.1:1/none"), cwd=REPO, capture_output=True,
        text=True, timeout=60,
    )  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert "--start-workers: with --workers 2" in done.stderr
