"""What every executor shares: running one item in a worker, and its error type.

Kept apart from ``executors`` so that an executor in a module of its own (``ray_executor``)
imports this, not the module that chooses among executors.
"""

from __future__ import annotations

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
