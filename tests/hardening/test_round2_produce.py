"""Issue 24, D12: Ctrl-C while ``gate produce`` starts its workers is quiet.

A spawned worker imports for a second or more before its initialiser ignores SIGINT;
Ctrl-C reaches the whole process group, so each starting worker printed a
KeyboardInterrupt traceback (the stop and the resume were right). The workers now start
with SIGINT ignored.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.utils.paths import REPO
from tests.utils.server import LiveServer, wait_until


@pytest.fixture
def db_url(sqlite_url: str) -> str:
    return sqlite_url  # the runner's side: one database is enough


def _spawned_children(pid: int) -> int:
    found = 0
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        parent = int(stat.rsplit(")", 1)[1].split()[1])
        if parent == pid and b"spawn_main" in cmdline:
            found += 1
    return found


def test_ctrl_c_while_workers_start_prints_no_traceback(
    live_server: LiveServer, tmp_path: Path
) -> None:
    plan = tmp_path / "paced.json"
    plan.write_text(json.dumps({"base": "null", "pace_s": 0.05}))
    command = [
        sys.executable, "-m", "gate_service.cli", "produce", "synthetic",
        "--plan", str(plan), "--url", live_server.url, "--workers", "4", "--quiet",
    ]  # fmt: skip
    process = subprocess.Popen(
        command,
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        # once the workers exist, and have begun their imports (before that, a SIGINT at
        # its default ends an interpreter that is still starting, without a word)
        wait_until(
            lambda: _spawned_children(process.pid) >= 4, 120, interval=0.01, message="4 workers"
        )
        time.sleep(0.8)
        os.killpg(process.pid, signal.SIGINT)  # Ctrl-C: the whole process group
        out, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 130, (out, err)
    assert "KeyboardInterrupt" not in err and "Traceback" not in err, err
    assert "SIGINT: stopping" in err
