"""The ``ray`` executor: each work item is a Ray task, placed by Ray on any node.

Only the items run on the cluster; the runner (registration, resume, posting in whole
items, progress, the stop on SIGINT/SIGTERM) stays in the driver, so the guarantees of
the local pool hold unchanged. Each task reserves the producer's ``resources()``
(default one CPU). Every node must have the project installed (with the producer's
extras) and whatever environment the producer reads (``MENAGERIE_ROOT`` for the
embodiment models); docs/ray.md shows a multi-node setup.

Ray is an optional extra (``pip install -e '.[ray]'``), imported only here.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Iterable, Iterator
from typing import Any

from schemas import ResultRow

from .base import WorkItem
from .work import POLL_SECONDS, ExecutorUnavailable, run_item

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
        self._task = ray.remote(max_retries=MAX_RETRIES, **self.options)(run_item)
        self._pending: dict[Any, WorkItem] = {}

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
                pending[self._task.remote(producer_name, item)] = item

        refill()
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=POLL_SECONDS)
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
        if self._connected_here:
            self._ray.shutdown()
