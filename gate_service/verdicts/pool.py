"""Claim evaluation off the request path: a bounded pool of worker processes.

Why processes, not threads: an evaluation is CPU-bound Python and numpy
(scikit-learn fits, bootstrap loops) that holds the GIL for long stretches; in
a thread it would slow every request the server answers meanwhile, and a thread
cannot be stopped at a time limit. A worker process shares no GIL with the
server, runs at a lower priority (`WORKER_NICENESS`) so the server's own
threads win the CPU, and is killed (and replaced) when it runs past the limit.

Bounds (``GATE_CLAIM_*`` settings):

- `workers` processes evaluate at once; up to `queue` more claims wait for one.
  A claim beyond those is refused at once (`Busy`: 503 with Retry-After), so
  waiting claims can never pile up without bound.
- `time_limit_s` per evaluation: the whole of it, reading and collapsing the rows
  included (the claim service passes what the read left of it as ``budget_s``; the
  time waiting in the queue for a worker does not count), and the hand-over of the
  data to the worker too. An evaluation past it is stopped and answered as `TimedOut`; the service
  turns that into an ``inconclusive`` verdict that says so and never stores it
  as the verdict of the data. Same spec, data and seed give the same verdict:
  a claim whose estimated cost exceeds the limit is refused up front
  (`claims.cost`, deterministic), and the wall-clock limit only stops what the
  estimate missed; its outcome is not a data verdict, so nothing cached
  depends on the machine's load.

Workers start on the first evaluation (the server itself never loads the
evaluators), or earlier where a caller asks (`EvaluationPool.start`), are
reused, and a pool is shared by every app of one process with the same bounds
(`pool_for`).

How they start: from a fork server (multiprocessing's ``forkserver`` where the
platform has one, else ``spawn``), a single-threaded process started once that imports
the evaluators (`PRELOAD`) before it forks each worker. A worker's start is then a fork,
not an interpreter that imports numpy, scipy, pydantic and scikit-learn's tree builder
again: each spawned worker spent 2-3 s of CPU on those imports, and the second of two
workers paid them again (docs/benchmarks.md, ``benchmarks/claims_api.py --paper``). The
fork server itself is never a fork of the threaded server. Starting and closing are
quiet at any moment, interpreter exit included: `close` stops the start in progress
before it stops the workers.
"""

from __future__ import annotations

import atexit
import math
import multiprocessing
import os
import queue as queue_module
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any, TypeVar

from ..errors import GateError

#: Worker processes run at this nice value: evaluation is background work, reads are not.
WORKER_NICENESS = 10
#: How long a new worker may take to import the evaluators before it counts as failed.
WORKER_START_S = 120.0
#: What the fork server imports once, before it forks any worker (`worker_imports`).
PRELOAD = "gate_service.verdicts.worker_imports"
#: How long interpreter exit waits for a start in progress (`_close_all`).
_EXIT_WAIT_S = 0.0
#: How often a worker's start checks whether the pool is closing meanwhile.
_START_POLL_S = 0.05


class Busy(GateError):
    """Every worker is busy and the queue is full: try again after `retry_after` seconds."""

    status_code = 503

    def __init__(self, detail: str, retry_after: int) -> None:
        super().__init__(detail)
        self.retry_after = retry_after


class WorkerFailed(GateError):
    """A worker process died (e.g. out of memory) or failed to start."""

    status_code = 503


@dataclass(frozen=True)
class TimedOut:
    """The evaluation ran past the time limit and was stopped."""

    limit_s: float


T = TypeVar("T")
#: What a worker runs: a module-level function (pickled by name) of (spec, data).
Job = Callable[[Any, Any], T]


def evaluation(spec: Any, data: Any) -> Any:
    """The job of a claim: its Evaluation (`claims.evaluate_claim`)."""
    from ..claims import evaluate_claim

    return evaluate_claim(spec, data)


def recorded_bootstraps(spec: Any, data: Any) -> list[tuple[str, Any]]:
    """The job of a bootstrap histogram: ``(what, BootstrapResult)`` of every bootstrap one
    evaluation of `spec` on `data` runs (`claims.resampling.recording_bootstraps`); the
    evaluation is deterministic, so these are the draws behind its verdict."""
    from ..claims import evaluate_claim
    from ..claims.resampling import recording_bootstraps

    with recording_bootstraps() as recorded:
        evaluate_claim(spec, data)
    return list(recorded)


def _one_blas_thread() -> None:
    """Limit this process's BLAS / OpenMP pools to one thread.

    The pool runs one evaluation per worker, with as many workers as the machine has
    cores to spare (GATE_CLAIM_WORKERS): a BLAS call that also spreads over every core
    (OpenBLAS's default) oversubscribes them, and its threads spin waiting for each
    other. On the 2-core machine with two workers, one `lstsq` of the two-way
    residuals (812 x 57) took 0.8 s with OpenBLAS's 2 threads and 0.01 s with one,
    with the same coefficients bit for bit; the paper's 38 verdicts on data/ are the
    same bytes either way (docs/benchmarks.md)."""
    try:
        from threadpoolctl import threadpool_limits  # scikit-learn's dependency
    except ImportError:  # pragma: no cover - then the library's default stays
        return
    threadpool_limits(limits=1)


def _worker_niceness() -> int:
    """The nice value of this pool's workers: `WORKER_NICENESS` above the caller's."""
    try:
        return min(19, os.nice(0) + WORKER_NICENESS)
    except OSError:  # pragma: no cover - no nice values on this platform
        return 0


def _lower_this_thread() -> None:
    """Lower the priority of the calling thread, and so of the processes it starts.

    On Linux a nice value belongs to a thread, and a child process starts with its
    parent thread's: the fork server started from this thread imports the evaluators
    at the workers' priority, not the server's, and the server's other threads keep
    theirs. Elsewhere a nice value is the whole process's, so nothing is changed there
    (the workers lower their own)."""
    if sys.platform != "linux":
        return
    try:
        os.nice(WORKER_NICENESS)
    except OSError:  # pragma: no cover
        pass


def _worker_main(connection: Connection, niceness: int) -> None:  # pragma: no cover - child
    # Ctrl-C reaches the whole foreground process group; the parent decides what
    # stops, and stops its workers itself (a worker's traceback would only be noise)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        lower = niceness - os.nice(0)
        if lower > 0:  # a fork server already started at the workers' priority: none
            os.nice(lower)
    except OSError:
        pass
    from ..claims import ClaimRefused, evaluate_claim  # noqa: F401 - loaded before "ready"

    _one_blas_thread()

    try:
        connection.send(("ready", None))
        while True:
            try:
                job = connection.recv()
            except EOFError:
                return
            run, spec, data = job
            try:
                answer = ("ok", run(spec, data))
            except ClaimRefused as exc:
                answer = ("refused", str(exc))
            except Exception as exc:  # reported to the caller, which raises it there
                answer = ("error", f"{type(exc).__name__}: {exc}")
            connection.send(answer)
    except OSError:  # the pool is gone (it closed, or its process exited): so is the worker
        return


def start_context() -> Any:
    """The multiprocessing context workers start in: a fork server that has imported
    `PRELOAD` where the platform has one, else spawn (no fork of a threaded server
    either way). The fork server is the process's one; its preload is set before it
    first starts (an import that fails there is left to each worker)."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload([PRELOAD])
        return context
    return multiprocessing.get_context("spawn")  # pragma: no cover - e.g. Windows


class _Worker:
    def __init__(self, context: Any, niceness: int) -> None:
        self.connection, child = context.Pipe()
        self.process = context.Process(
            target=_worker_main, args=(child, niceness), daemon=True
        )
        self.process.start()
        child.close()
        self.ready = False

    def wait_ready(self, closing: threading.Event | None = None) -> bool:
        """Wait until the worker has imported the evaluators: True when it has, False
        when `closing` was set meanwhile (the worker is stopped then); raises
        WorkerFailed when it exits or takes longer than `WORKER_START_S`."""
        if self.ready:
            return True
        deadline = time.monotonic() + WORKER_START_S
        while not self.connection.poll(_START_POLL_S if closing is not None else WORKER_START_S):
            if closing is not None and closing.is_set():
                self.stop()
                return False
            if time.monotonic() > deadline:
                self.stop()
                raise WorkerFailed(
                    f"an evaluation worker did not start within {WORKER_START_S:g} s"
                )
        try:
            self.connection.recv()
        except EOFError:
            self.stop()
            raise WorkerFailed(
                f"an evaluation worker exited while starting (code {self.process.exitcode})"
            ) from None
        self.ready = True
        return True

    def stop(self) -> None:
        if self.process.is_alive():
            self.process.kill()
        self.process.join(timeout=10)
        self.connection.close()


class EvaluationPool:
    """`workers` evaluation processes, `queue` waiting places, `time_limit_s` per claim."""

    def __init__(self, *, workers: int, queue: int, time_limit_s: float) -> None:
        if workers < 1 or queue < 0 or not time_limit_s > 0:
            raise ValueError("an evaluation pool needs workers >= 1, queue >= 0, a positive limit")
        self.workers = workers
        self.queue = queue
        self.time_limit_s = time_limit_s
        self.capacity = workers + queue
        self._context = start_context()
        self._niceness = _worker_niceness()
        self._admitted = threading.BoundedSemaphore(self.capacity)
        # an idle worker, or None for a place whose worker is not started (or was killed);
        # last in, first out: a warm worker is reused before another one is started
        self._idle: queue_module.LifoQueue[_Worker | None] = queue_module.LifoQueue()
        for _ in range(workers):
            self._idle.put(None)
        self._lock = threading.Lock()
        self._live: set[_Worker] = set()
        self._mean_s = 1.0  # a running mean of evaluation times, for Retry-After
        self._closed = False
        self._closing = threading.Event()  # set by `close`: a start in progress stops
        self._starter: threading.Thread | None = None

    @contextmanager
    def admitted(self) -> Iterator[None]:
        """Hold one of the pool's places (running or waiting) or raise `Busy` at once."""
        if not self._admitted.acquire(blocking=False):
            retry = max(1, min(60, math.ceil(self._mean_s * self.capacity / self.workers)))
            raise Busy(
                f"the gate is evaluating {self.workers} claims and {self.queue} more are "
                f"waiting (GATE_CLAIM_WORKERS, GATE_CLAIM_QUEUE); retry in {retry} s",
                retry,
            )
        try:
            yield
        finally:
            self._admitted.release()

    def start(self) -> None:
        """Start the workers now, in a background thread, instead of on the first
        evaluation: for a caller that knows claims are coming and has other work to do
        meanwhile (`gate demo` starts them while it loads the data). Returns at once;
        a claim that arrives before they are ready waits for the first one. Starting
        twice, or after `close`, does nothing."""
        with self._lock:
            if self._starter is not None or self._closing.is_set():
                return
            # every place is taken here, before the thread runs, so that a claim arriving
            # meanwhile waits for these workers instead of starting one of its own
            places: list[_Worker | None] = []
            while True:
                try:
                    places.append(self._idle.get_nowait())
                except queue_module.Empty:
                    break
            self._starter = threading.Thread(
                target=self._warm, args=(places,), name="gate-pool-start", daemon=True
            )
            self._starter.start()

    def _warm(self, places: list[_Worker | None]) -> None:
        """Start every worker at once: a worker started later, while claims run, would
        cost a start in the middle of the load that reads must not feel. Runs in the
        start thread, at the workers' priority (`_lower_this_thread`), so the fork server
        it starts imports the evaluators at theirs. Quiet when the pool closes meanwhile
        (e.g. at interpreter exit): what it started is stopped and it returns."""
        _lower_this_thread()
        started: list[_Worker | None] = []
        for place in places:
            if place is None and not self._closing.is_set():
                try:
                    place = _Worker(self._context, self._niceness)
                except Exception:
                    if not self._closing.is_set():
                        raise
                    place = None
                else:
                    with self._lock:
                        self._live.add(place)
            started.append(place)
        for worker in started:
            if worker is None:
                self._idle.put(None)  # started when a claim needs it (or never: closing)
                continue
            try:
                ready = worker.wait_ready(self._closing)
            except (WorkerFailed, OSError):
                ready = False
                worker.stop()
            if not ready:
                with self._lock:
                    self._live.discard(worker)
                self._idle.put(None)  # started again when a claim needs it
                continue
            self._idle.put(worker)

    def _take(self) -> _Worker:
        self.start()  # the first claim starts every worker (at once, in the start thread)
        worker = self._idle.get()
        if worker is None:
            try:
                worker = _Worker(self._context, self._niceness)
                with self._lock:
                    self._live.add(worker)
                worker.wait_ready()
            except BaseException:
                if worker is not None:
                    worker.stop()
                    with self._lock:
                        self._live.discard(worker)
                self._idle.put(None)
                raise
        return worker

    def _discard(self, worker: _Worker) -> None:
        worker.stop()
        with self._lock:
            self._live.discard(worker)
        self._idle.put(None)

    def evaluate(self, spec: Any, data: Any, budget_s: float | None = None) -> Any:
        """The Evaluation of `spec` on `data` in a worker, or `TimedOut` (`run` of
        `evaluation`)."""
        return self.run(evaluation, spec, data, budget_s)

    def run(self, job: Job[T], spec: Any, data: Any, budget_s: float | None = None) -> T | TimedOut:
        """``job(spec, data)`` in a worker, or `TimedOut` past the time limit.

        `job` is a module-level function (it is pickled by name), e.g. `evaluation` or
        `recorded_bootstraps`. ``budget_s``: the seconds left of `time_limit_s` (the
        caller's read of the data took the rest; default the whole limit), counted from
        the moment a worker takes the claim, the hand-over of the data included. Blocks
        until a worker is free (call it inside `admitted`). Raises ClaimRefused as the
        evaluator did, `WorkerFailed` if the worker died.
        """
        from ..claims import ClaimRefused

        budget = self.time_limit_s if budget_s is None else min(budget_s, self.time_limit_s)
        if budget <= 0:
            return TimedOut(self.time_limit_s)
        worker = self._take()
        started = time.monotonic()
        try:
            worker.connection.send((job, spec, data))
            left = budget - (time.monotonic() - started)
            if left <= 0 or not worker.connection.poll(left):
                self._discard(worker)
                return TimedOut(self.time_limit_s)
            status, value = worker.connection.recv()
        except (EOFError, OSError, BrokenPipeError):
            code = worker.process.exitcode
            self._discard(worker)
            raise WorkerFailed(
                f"the evaluation worker exited (code {code}) before it finished the claim"
            ) from None
        except BaseException:
            self._discard(worker)
            raise
        self._idle.put(worker)
        self._mean_s = 0.8 * self._mean_s + 0.2 * (time.monotonic() - started)
        if status == "refused":
            raise ClaimRefused(value)
        if status == "error":
            raise RuntimeError(f"claim evaluation failed: {value}")
        result: T = value
        return result

    def wait_started(self, timeout_s: float) -> bool:
        """`start` the workers and wait up to `timeout_s` for every one to be ready (or to
        have failed to start, leaving its place to the next claim): whether the start has
        ended. For a caller that must not time the start (a benchmark)."""
        self.start()
        starter = self._starter
        if starter is not None:
            starter.join(timeout=timeout_s)
        return not self.starting

    @property
    def starting(self) -> bool:
        """Whether the start thread is still running (starting workers)."""
        return self._starter is not None and self._starter.is_alive()

    def close(self, *, wait_s: float = 10.0) -> None:
        """Stop every worker (at exit): first the start in progress, if any (waiting up
        to `wait_s` for it, e.g. for a fork server still importing), then the workers."""
        self._closed = True
        self._closing.set()
        starter = self._starter
        if starter is not None and starter is not threading.current_thread():
            starter.join(timeout=wait_s)
        with self._lock:
            live = list(self._live)
            self._live.clear()
        for worker in live:
            worker.stop()


_POOLS: dict[tuple[int, int, float], EvaluationPool] = {}
_POOLS_LOCK = threading.Lock()


def pool_for(workers: int, queue: int, time_limit_s: float) -> EvaluationPool:
    """The process's pool with these bounds (one per distinct bounds, made on first use)."""
    key = (workers, queue, float(time_limit_s))
    with _POOLS_LOCK:
        pool = _POOLS.get(key)
        if pool is None:
            pool = _POOLS[key] = EvaluationPool(
                workers=workers, queue=queue, time_limit_s=time_limit_s
            )
        return pool


@atexit.register
def _close_all() -> None:
    with _POOLS_LOCK:
        pools = list(_POOLS.values())
    starting = False
    for pool in pools:
        # a start still in progress is not waited for: that would only delay the exit
        pool.close(wait_s=_EXIT_WAIT_S)
        starting = starting or pool.starting
    if starting:
        _stop_fork_server()


def _stop_fork_server() -> None:
    """Kill this process's fork server, at exit with a worker's start still in progress:
    it would otherwise go on importing the evaluators (at low priority, for as long as
    that takes on a busy machine) after this process has gone. The start thread then
    sees its fork server gone and ends quietly (the pool is closing). multiprocessing
    has no public call for this (`ForkServer._stop` waits for the import to finish), so
    its pid is read where CPython keeps it; without one, nothing is done."""
    from multiprocessing import forkserver

    pid = getattr(getattr(forkserver, "_forkserver", None), "_forkserver_pid", None)
    if not isinstance(pid, int):
        return
    try:
        # stopped first, so that it forks no worker while its children are found
        os.kill(pid, signal.SIGSTOP)
    except OSError:  # pragma: no cover - already gone
        return
    _wait_stopped(pid)
    # A worker it has forked whose start data this process had not yet written would
    # read an empty pipe once this process exits and print "EOFError: Ran out of input"
    # under the exit: it goes first.
    for child in _children(pid):
        try:
            os.kill(child, signal.SIGKILL)
        except OSError:  # pragma: no cover - already gone
            pass
    try:
        os.kill(pid, signal.SIGKILL)
    except OSError:  # pragma: no cover - already gone
        pass


def _proc_stat(pid: int | str) -> list[str] | None:
    """The fields of /proc/PID/stat after the command name ([0] state, [1] parent pid),
    or None where there is none (not Linux, or the process is gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None


def _wait_stopped(pid: int, timeout_s: float = 0.5) -> None:
    """Until ``pid`` is stopped (its /proc state ``T``), for at most ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        fields = _proc_stat(pid)
        if not fields or fields[0] in ("T", "t", "Z", "X"):
            return  # stopped, gone, or no /proc to wait on
        time.sleep(0.005)


def _children(pid: int) -> list[int]:
    """The pids whose parent is ``pid``, read from /proc (empty where there is none)."""
    try:
        names = os.listdir("/proc")
    except OSError:
        return []
    stats = ((int(name), _proc_stat(name)) for name in names if name.isdigit())
    return [child for child, fields in stats if fields and fields[1:2] == [str(pid)]]
