"""Choosing an executor: Ray's task options, a clear line where Ray is missing, and the
phases workers report for the progress bar."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time

import pytest

from producers.base import begin_item, end_item, report_phase
from producers.executors import InlineExecutor, LocalExecutor, PhaseBoard, make_executor
from producers.ray_executor import task_options
from producers.synthetic import SyntheticProducer
from tests.utils.paths import REPO
from tests.utils.server import LiveServer


def test_resources_become_ray_task_options() -> None:
    assert task_options({}) == {"num_cpus": 1.0}
    assert task_options({"num_cpus": 2, "num_gpus": 0.5}) == {"num_cpus": 2, "num_gpus": 0.5}
    assert task_options({"memory": 1e9, "mjx_gpu": 1}) == {
        "num_cpus": 1.0,
        "memory": 1e9,
        "resources": {"mjx_gpu": 1},
    }


def test_unknown_executor() -> None:
    with pytest.raises(ValueError, match="unknown executor 'dask' \\(known: local, ray\\)"):
        make_executor("dask", 1)


def test_missing_ray_extra_is_one_line_and_exit_2(live_server: LiveServer) -> None:
    # the ray module made unimportable, as in an install without the extra
    code = (
        "import sys; sys.modules['ray'] = None; from gate_service.cli import main; "
        f"sys.exit(main(['produce', 'synthetic', '--plan', 'smoke', '--url', "
        f"'{live_server.url}', '--executor', 'ray']))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=120
    )
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1, done.stderr
    assert "the ray executor needs the ray extra: install it with pip install" in done.stderr


class RecordingBoard(PhaseBoard):
    """A PhaseBoard that also keeps every report it was given."""

    def __init__(self) -> None:
        super().__init__()
        self.notes: list[tuple[int, str, str]] = []

    def note(self, worker: int, item: str, phase: str, at: float) -> None:
        self.notes.append((worker, item, phase))
        super().note(worker, item, phase, at)


def test_workers_report_each_items_phases_to_the_runner() -> None:
    items = list(SyntheticProducer().work("smoke"))[:3]
    executor = LocalExecutor(1)  # a real spawned worker: its reports cross a queue
    board = executor.phases = RecordingBoard()
    try:
        finished = list(executor.map_unordered("synthetic", items, threading.Event()))
        assert len(finished) == 3
        deadline = time.monotonic() + 30
        while len([n for n in board.notes if n[2] == ""]) < 3 and time.monotonic() < deadline:
            time.sleep(0.05)  # the reader thread moves the last reports
    finally:
        executor.close()
    (worker,) = {n[0] for n in board.notes}
    assert worker != os.getpid()
    first = items[0].label()
    # the first item loads the producer (the slow start-up a bar must not hide), then runs
    assert board.notes[:3] == [
        (worker, first, "running"),
        (worker, first, "loading producer synthetic"),
        (worker, first, "running"),
    ]
    assert [n for n in board.notes if n[2] == ""] == [(worker, i.label(), "") for i in items]
    assert board.running() == []  # every item ended


def test_the_inline_executor_reports_phases_in_this_process() -> None:
    executor = InlineExecutor()
    seen: list[tuple[str, str, float]] = []
    try:
        report = executor.phases.note
        executor.phases.note = lambda w, i, p, a: (seen.append((i, p, a)), report(w, i, p, a))  # type: ignore[method-assign]
        begin_item("a→b #0")
        report_phase("transfer")
        assert [(i, p) for i, p, _ in executor.phases.running()] == [("a→b #0", "transfer")]
        end_item()
        assert executor.phases.running() == []
    finally:
        executor.close()
    report_phase("after close")  # a no-op outside a runner
    assert [p for _, p, _ in seen] == ["running", "transfer", ""]
