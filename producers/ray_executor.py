"""The ``ray`` executor: each work item is a Ray task, placed by Ray on any node.

Only the items run on the cluster; the runner (registration, resume, posting in whole
items, progress, the stop on SIGINT/SIGTERM) stays in the driver, so the guarantees of
the local pool hold unchanged. Each task reserves the producer's ``resources()``
(default one CPU). Every node must have the project installed (with the producer's
extras) and whatever environment the producer reads (``MENAGERIE_ROOT`` for the
embodiment models); docs/ray.md shows a multi-node setup.

Phases: each task reports its item's phases (`base.report_phase`) to one small actor
of the driver's (`PhaseRelay`, no CPU reserved), which the driver drains while it waits
for tasks, onto ``phases`` (a `PhaseBoard`): the progress bar shows the running items'
phases, and ticks, as with the local pool.

Ray is an optional extra (``pip install -e '.[ray]'``), imported only here.
"""

from __future__ import annotations

import logging
import os
import threading
import time
from collections.abc import Iterable, Iterator
from typing import Any

from schemas import ResultRow

from .base import WorkItem, set_phase_sink
from .work import POLL_SECONDS, ExecutorUnavailable, PhaseBoard, run_item

RAY_INSTALL = "pip install -e '.[ray]' (or pip install 'cross-embodiment-gate[ray]')"
#: Task options Ray takes by name; any other resource goes into ``resources=``.
_NAMED = ("num_cpus", "num_gpus", "memory")
#: Ray re-runs a task whose worker or node died this many times (not a task's own error).
MAX_RETRIES = 3


def task_options(resources: dict[str, float]) -> dict[str, Any]:
    """``ray.remote`` options for ``resources`` (``{"num_cpus": 1}`` when none are given)."""
    wanted = {"num_cpus": 1.0, **resources}
    options: dict[str, Any] = {k: wanted.pop(k) for k in _NAMED if k in wanted}
    if wanted:
        options["resources"] = wanted
    return options


#: How often the driver collects the tasks' phase reports from the relay.
PHASE_DRAIN_S = 1.0
#: How long `close` waits for the last phase reports.
PHASE_CLOSE_WAIT_S = 5.0


class PhaseRelay:
    """The tasks' phase reports, held until the driver drains them (a Ray actor)."""

    def __init__(self) -> None:
        self._notes: list[tuple[int, str, str, float]] = []

    def note(self, worker: int, item: str, phase: str, at: float) -> None:
        self._notes.append((worker, item, phase, at))

    def drain(self) -> list[tuple[int, str, str, float]]:
        notes, self._notes = self._notes, []
        return notes


def run_item_reporting(relay: Any, producer_name: str, item: WorkItem) -> list[ResultRow]:
    """`work.run_item` in a Ray task, its phases sent to the driver's `relay` (fire and
    forget: a report never waits, and a lost one only leaves the bar a phase behind)."""
    worker = os.getpid()

    def sink(label: str, phase: str) -> None:
        relay.note.remote(worker, label, phase, time.time())

    set_phase_sink(sink)
    try:
        return run_item(producer_name, item)
    finally:
        set_phase_sink(None)


class RayExecutor:
    """Items as Ray tasks on the cluster at ``address`` (None: a new local cluster)."""

    def __init__(self, *, address: str | None, resources: dict[str, float]) -> None:
        try:
            import ray
        except ImportError as missing:
            raise ExecutorUnavailable(
                f"the ray executor needs the ray extra: install it with {RAY_INSTALL}"
            ) from missing
        self._ray = ray
        self._connected_here = not ray.is_initialized()
        if self._connected_here:
            try:
                ray.init(
                    address=address,
                    include_dashboard=False,
                    log_to_driver=False,  # a worker's output stays in its node's log files
                    logging_level=logging.WARNING,
                )
            except (ConnectionError, RuntimeError, ValueError) as failed:
                where = address or "a new local cluster"
                raise ExecutorUnavailable(f"ray: cannot start or join {where}: {failed}") from None
        self.options = task_options(resources)
        self._task = ray.remote(max_retries=MAX_RETRIES, **self.options)(run_item_reporting)
        self._pending: dict[Any, WorkItem] = {}
        self.phases = PhaseBoard()
        self._relay: Any = ray.remote(num_cpus=0)(PhaseRelay).remote()
        self._draining: Any = None  # the drain in flight, if any
        self._drained_at = 0.0

    def _drain_phases(self, *, wait_s: float = 0.0) -> None:
        """Move the tasks' phase reports onto `phases`, without blocking the driver: one
        drain of the relay is in flight at a time (asked for at most every
        `PHASE_DRAIN_S`), collected once it is ready, or within `wait_s`."""
        ray = self._ray
        try:
            if self._draining is not None:
                ready, _ = ray.wait([self._draining], num_returns=1, timeout=wait_s)
                if not ready:
                    return
                for worker, item, phase, at in ray.get(self._draining):
                    self.phases.note(worker, item, phase, at)
                self._draining = None
            now = time.monotonic()
            if now - self._drained_at >= PHASE_DRAIN_S or wait_s > 0:
                self._drained_at = now
                self._draining = self._relay.drain.remote()
        except Exception:  # noqa: BLE001 - progress must never fail a run
            self._draining = None

    def _window(self) -> int:
        """Tasks in flight: twice what the cluster can run at once, so nodes never idle
        while results are posted, and a stop has little to cancel."""
        cpus = float(self._ray.cluster_resources().get("CPU", 1.0))
        per_task = float(self.options.get("num_cpus", 1.0)) or 1.0
        return max(2, 2 * int(cpus / per_task))

    def map_unordered(
        self, producer_name: str, items: Iterable[WorkItem], stop: threading.Event
    ) -> Iterator[tuple[WorkItem, list[ResultRow]]]:
        ray, pending = self._ray, self._pending
        queue = iter(items)
        window = self._window()

        def refill() -> None:
            while len(pending) < window and not stop.is_set():
                item = next(queue, None)
                if item is None:
                    return
                pending[self._task.remote(self._relay, producer_name, item)] = item

        refill()
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=POLL_SECONDS)
            self._drain_phases()
            if ready or stop.is_set():  # every task finished by now
                ready, _ = ray.wait(list(pending), num_returns=len(pending), timeout=0)
            for ref in ready:
                item = pending.pop(ref)
                try:
                    rows: list[ResultRow] = ray.get(ref)
                except Exception:
                    if stop.is_set():  # ended by the interruption: not a finished item
                        continue
                    raise
                yield item, rows
            if stop.is_set():
                return
            refill()

    def close(self) -> None:
        for ref in list(self._pending):
            try:
                self._ray.cancel(ref, force=True)
            except Exception:  # already finished or its worker is gone: nothing to end
                pass
        self._pending.clear()
        # the last reports: the drain in flight, then one more for what came after it
        for _ in range(3):
            self._drain_phases(wait_s=PHASE_CLOSE_WAIT_S)
        try:
            self._ray.kill(self._relay)
        except Exception:  # noqa: BLE001 - gone with its node: nothing to end
            pass
        if self._connected_here:
            self._ray.shutdown()
