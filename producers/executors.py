"""Executors run work items somewhere and hand back their rows, in completion order.

``local`` is a process pool on this machine. The interface is all the runner knows,
so a distributed executor (Ray, a batch queue) can be added without touching
producers: it only has to run ``run_item(producer_name, item)`` somewhere.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
import time
from collections.abc import Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Protocol

from schemas import ResultRow

from .base import Producer, WorkItem
from .registry import load_producer

_WORKER_PRODUCERS: dict[str, Producer] = {}


def run_item(producer_name: str, item: WorkItem) -> list[ResultRow]:
    """Run one item in this process, building the producer once per process."""
    producer = _WORKER_PRODUCERS.get(producer_name)
    if producer is None:
        producer = _WORKER_PRODUCERS[producer_name] = load_producer(producer_name)
    return producer.run(item)


def _exit_with_parent(parent: int) -> None:
    """Worker initialiser: end this worker when the runner that started it is gone.

    A pool's workers hold both ends of their task queue, so a runner killed with
    SIGKILL would otherwise leave them waiting forever (each with its simulators
    and JAX runtime loaded).
    """

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(0)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


class Executor(Protocol):
    def map_unordered(
        self, producer_name: str, items: Iterable[WorkItem]
    ) -> Iterator[tuple[WorkItem, list[ResultRow]]]: ...

    def close(self) -> None: ...


class InlineExecutor:
    """Runs items one after another in this process (workers=0; handy for debugging)."""

    def map_unordered(
        self, producer_name: str, items: Iterable[WorkItem]
    ) -> Iterator[tuple[WorkItem, list[ResultRow]]]:
        for item in items:
            yield item, run_item(producer_name, item)

    def close(self) -> None:
        pass


class LocalExecutor:
    """A process pool. Spawned workers, so simulation libraries start clean in each."""

    def __init__(self, workers: int) -> None:
        self.workers = max(1, workers)
        self._pool = ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_exit_with_parent,
            initargs=(os.getpid(),),
        )

    def map_unordered(
        self, producer_name: str, items: Iterable[WorkItem]
    ) -> Iterator[tuple[WorkItem, list[ResultRow]]]:
        pending: dict[Future[list[ResultRow]], WorkItem] = {}
        queue = iter(items)
        window = 2 * self.workers  # bounded look-ahead: results post while others run

        def refill() -> None:
            while len(pending) < window:
                item = next(queue, None)
                if item is None:
                    return
                pending[self._pool.submit(run_item, producer_name, item)] = item

        refill()
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                item = pending.pop(future)
                yield item, future.result()
            refill()

    def close(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)


def make_executor(name: str, workers: int) -> Executor:
    if name == "local":
        return InlineExecutor() if workers == 0 else LocalExecutor(workers)
    raise ValueError(f"executor: unknown executor {name!r} (known: local)")
