"""Executors run work items somewhere and hand back their rows, in completion order.

``local`` is a process pool on this machine; ``ray`` (``producers.ray_executor``) runs
items as tasks of a Ray cluster. The interface is all the runner knows: an executor
only has to run ``run_item(producer_name, item)`` somewhere, stop handing out items
once ``stop`` is set (yielding the items already finished), and end whatever still
runs on ``close``.
"""

from __future__ import annotations

import multiprocessing
import os
import queue
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, Protocol

from schemas import ResultRow

from .base import WorkItem, set_phase_sink
from .work import POLL_SECONDS, ExecutorUnavailable, PhaseBoard, run_item

__all__ = [
    "POLL_SECONDS",
    "Executor",
    "ExecutorUnavailable",
    "InlineExecutor",
    "LocalExecutor",
    "PhaseBoard",
    "make_executor",
    "run_item",
]


def _queue_sink(queue: Any) -> Callable[[str, str], None]:
    pid = os.getpid()

    def sink(item: str, phase: str) -> None:
        queue.put_nowait((pid, item, phase, time.time()))

    return sink


def _start_worker(parent: int, phases: Any = None) -> None:
    """Worker initialiser: phases go to the runner's queue, and the worker ends when the
    runner that started it is gone.

    A pool's workers hold both ends of their task queue, so a runner killed with
    SIGKILL would otherwise leave them waiting forever (each with its simulators
    and JAX runtime loaded).
    """
    if phases is not None:
        set_phase_sink(_queue_sink(phases))

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(0)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()
    # Ctrl-C reaches the whole foreground process group; the runner decides what stops
    # (finished items are posted, running ones ended), so a worker must not die mid-item
    # with a traceback of its own.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class Executor(Protocol):
    def map_unordered(
        self, producer_name: str, items: Iterable[WorkItem], stop: threading.Event
    ) -> Iterator[tuple[WorkItem, list[ResultRow]]]:
        """Each item with its rows, as they finish; after ``stop`` is set, only those
        already finished, then the iterator ends."""
        ...

    def close(self) -> None:
        """End anything still running (an interrupted run does not wait for it)."""
        ...


class InlineExecutor:
    """Runs items one after another in this process (workers=0; handy for debugging)."""

    def __init__(self) -> None:
        self.phases = PhaseBoard()
        set_phase_sink(lambda item, phase: self.phases.note(0, item, phase, time.time()))

    def map_unordered(
        self, producer_name: str, items: Iterable[WorkItem], stop: threading.Event
    ) -> Iterator[tuple[WorkItem, list[ResultRow]]]:
        # the item in progress runs in this thread, so a stop waits for it to finish
        for item in items:
            if stop.is_set():
                return
            yield item, run_item(producer_name, item)

    def close(self) -> None:
        set_phase_sink(None)


class LocalExecutor:
    """A process pool. Spawned workers, so simulation libraries start clean in each."""

    def __init__(self, workers: int) -> None:
        self.workers = max(1, workers)
        context = multiprocessing.get_context("spawn")
        self.phases = PhaseBoard()
        self._phase_queue: Any = context.Queue()
        self._pool = ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=context,
            initializer=_start_worker,
            initargs=(os.getpid(), self._phase_queue),
        )
        self._reading = threading.Event()
        self._reader = threading.Thread(target=self._read_phases, name="phases", daemon=True)
        self._reader.start()
        self._start_workers()

    def _read_phases(self) -> None:
        """Move the workers' phase reports onto `phases` until `close`."""
        while not self._reading.is_set():
            try:
                worker, item, phase, at = self._phase_queue.get(timeout=POLL_SECONDS)
            except queue.Empty:
                continue
            except (EOFError, OSError, ValueError):  # the queue was closed
                return
            self.phases.note(worker, item, phase, at)

    def _start_workers(self) -> None:
        """Start every worker now, with SIGINT ignored while they are spawned.

        A spawned worker imports for a second or more before its initialiser ignores
        SIGINT; a Ctrl-C then (it reaches the whole process group) printed a
        KeyboardInterrupt traceback from each. An ignored SIGINT stays ignored across
        exec, and Python installs its KeyboardInterrupt handler only where SIGINT is at
        its default, so the workers never see one. The parent ignores SIGINT only for
        the moment the processes are forked (the submits return once they are).
        """
        if threading.current_thread() is not threading.main_thread():
            return  # only the main thread may change a handler; workers start on demand
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            # one submit per worker: the pool spawns a process for each (none is idle yet)
            started = [self._pool.submit(os.getpid) for _ in range(self.workers)]
        finally:
            signal.signal(signal.SIGINT, previous)
        for future in started:
            future.add_done_callback(lambda f: f.exception())  # nothing to wait for

    def map_unordered(
        self, producer_name: str, items: Iterable[WorkItem], stop: threading.Event
    ) -> Iterator[tuple[WorkItem, list[ResultRow]]]:
        pending: dict[Future[list[ResultRow]], WorkItem] = {}
        queue = iter(items)
        window = 2 * self.workers  # bounded look-ahead: results post while others run

        def refill() -> None:
            while len(pending) < window and not stop.is_set():
                item = next(queue, None)
                if item is None:
                    return
                pending[self._pool.submit(run_item, producer_name, item)] = item

        refill()
        while pending:
            done, _ = wait(pending, timeout=POLL_SECONDS, return_when=FIRST_COMPLETED)
            if stop.is_set():  # what finished by now, and nothing more
                done = {future for future in pending if future.done()}
            for future in done:
                item = pending.pop(future)
                if stop.is_set() and future.exception() is not None:
                    continue  # not a finished item; the next run runs it (and shows why)
                yield item, future.result()
            if stop.is_set():
                return
            refill()

    def close(self) -> None:
        # No public way to end a running task before Python 3.14 (terminate_workers):
        # an interrupted run ends its workers' processes rather than wait for their items.
        workers = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for process in workers:
            if process.is_alive():
                process.terminate()
        for process in workers:
            process.join(timeout=5)
        self._reading.set()
        self._reader.join(timeout=2)
        self._phase_queue.close()
        self._phase_queue.cancel_join_thread()  # a terminated worker may hold its lock


EXECUTORS = ("local", "ray")


def make_executor(
    name: str,
    workers: int,
    *,
    ray_address: str | None = None,
    resources: dict[str, float] | None = None,
) -> Executor:
    """``local``: ``workers`` processes here (0: inline); ``ray``: tasks on the Ray
    cluster at ``ray_address`` (None: a new local one), each reserving ``resources``."""
    if name == "local":
        return InlineExecutor() if workers == 0 else LocalExecutor(workers)
    if name == "ray":
        from .ray_executor import RayExecutor

        return RayExecutor(address=ray_address, resources=resources or {})
    raise ValueError(f"executor: unknown executor {name!r} (known: {', '.join(EXECUTORS)})")
