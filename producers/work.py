"""What every executor shares: running one item in a worker, its error type, and the
board of the phases its workers report.

Kept apart from ``executors`` so that an executor in a module of its own (``ray_executor``)
imports this, not the module that chooses among executors.
"""

from __future__ import annotations

import threading
import time

from schemas import ResultRow

from .base import Producer, WorkItem, begin_item, end_item, report_phase
from .registry import load_producer

#: How often a waiting executor looks at the stop flag (seconds).
POLL_SECONDS = 0.2


class ExecutorUnavailable(RuntimeError):
    """The executor cannot run here (an optional extra is missing, no cluster to join)."""


_WORKER_PRODUCERS: dict[str, Producer] = {}


def run_item(producer_name: str, item: WorkItem) -> list[ResultRow]:
    """Run one item in this process, building the producer once per process."""
    producer = _WORKER_PRODUCERS.get(producer_name)
    begin_item(item.label())
    try:
        if producer is None:  # the first item of a worker: imports can take a while
            report_phase(f"loading producer {producer_name}")
            producer = _WORKER_PRODUCERS[producer_name] = load_producer(producer_name)
            report_phase("running")
        return producer.run(item)
    finally:
        end_item()


class PhaseBoard:
    """What each worker's item is doing, as its worker reported (`base.report_phase`):
    the progress bar's phase-level view inside long items. Thread-safe."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._running: dict[int, tuple[str, str, float]] = {}  # worker -> (item, phase, since)

    def note(self, worker: int, item: str, phase: str, at: float) -> None:
        with self._lock:
            if phase:
                self._running[worker] = (item, phase, at)
            else:
                self._running.pop(worker, None)

    def running(self, now: float | None = None) -> list[tuple[str, str, float]]:
        """(item, phase, seconds in it) of every item running now, longest first."""
        now = time.time() if now is None else now
        with self._lock:
            found = [
                (item, phase, max(0.0, now - at)) for item, phase, at in self._running.values()
            ]
        return sorted(found, key=lambda entry: -entry[2])
