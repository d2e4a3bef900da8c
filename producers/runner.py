"""The producer runner: register, resume, execute, post, report (DESIGN §8).

Simulation code never sees HTTP: producers return rows, the runner posts them. An
item's rows are always posted together, so a run killed at any moment leaves whole
items or nothing of them, and running the same plan again skips every stored key.

Before any item runs, every experiment of the plan records the run's protocol
(``producers.protocol``): a plan whose protocol differs from the one that made the
stored rows is refused, so rows of two protocols never mix. SIGINT or SIGTERM stops a
run cleanly (``producers.stopping``): nothing more is handed out, finished items are
posted, and the summary says how many are stored.

Who registers what: the runner registers an experiment only when the service does not
hold it yet, which needs an ``admin`` token; a ``producer`` token runs plans against
experiments an admin registered (entities, protocols and rows need only ``producer``).
"""

from __future__ import annotations

import math
import shutil
import sys
import threading
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import TextIO

from schemas import ExperimentInfo, ProducerInfo, ResultRow
from schemas.experiments import ExperimentProtocol

from .base import Producer, WorkItem
from .client import GateClient, ServiceRefused
from .deciding import UntilDecided
from .executors import PhaseBoard, make_executor
from .protocol import plan_protocols
from .registry import load_producer
from .stopping import StopOnSignals


@dataclass(frozen=True)
class RunSummary:
    producer: str
    plan: str
    run_id: str
    items_total: int
    items_run: int  # items whose rows this run posted
    items_skipped: int
    rows_posted: int
    inserted: int
    duplicates: int
    wall_s: float
    #: the signal that stopped the run early (``SIGINT``, ``SIGTERM``), None if it ran out
    interrupted: str | None = None
    #: the signal's number, for the exit status 128 + n
    signum: int | None = None
    #: why the run stopped before the plan ran out because its claims were decided
    #: (``--until-decided``); the items left were not run for that reason
    decided: str | None = None

    @property
    def items_left(self) -> int:
        return self.items_total - self.items_skipped - self.items_run

    def line(self) -> str:
        text = (
            f"{self.producer} plan {self.plan}: {self.items_run} items run, "
            f"{self.items_skipped} skipped (already stored), {self.rows_posted} rows posted "
            f"({self.inserted} inserted, {self.duplicates} duplicates) in {self.wall_s:.1f} s"
        )
        if self.interrupted is not None:
            text += (
                f"\ninterrupted: {self.items_run} items stored; run again to resume "
                f"({self.items_left} items left)"
            )
        if self.decided is not None:
            text += f"\ndecided: {self.items_left} items not run: {self.decided}"
        return text


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


@dataclass
class Progress:
    """A one-line progress bar on a terminal; periodic lines otherwise.

    It ticks on its own (`ticking`): a line at once, then every ``tick_s`` seconds
    whether or not an item finished, with the phase each running item is in (``status``,
    from the executor's `PhaseBoard`), so a run is never silent while its workers start
    or a long item runs. The ETA is shown once ``eta_after`` items are done (default
    one), from the time per item smoothed over windows of at least ``window_s`` (an
    exponential moving average with weight ``smoothing`` on the newest window). Until a
    second window is measured, the first items' mean since the start stands in for it
    (worker start-up included, so it errs long); after that the wait for the first item
    (start-up, imports, compilation) no longer enters it.
    """

    total: int
    label: str
    stream: TextIO = field(default_factory=lambda: sys.stderr)
    enabled: bool = True
    clock: Callable[[], float] = time.monotonic
    eta_after: int = 1
    window_s: float = 1.0
    smoothing: float = 0.3
    tick_s: float = 5.0
    #: what the running items are doing (a short text), asked at every line
    status: Callable[[], str] | None = None
    started: float = -1.0
    done: int = 0
    rows: int = 0
    phase: str = ""  # what the run itself is doing before its items run
    _last_line: float = -math.inf
    _mark: tuple[float, int] | None = None  # (time, done) where the current window began
    _since_first: tuple[float, int] | None = None
    _per_item: float | None = None  # smoothed seconds per item
    _lock: threading.Lock = field(default_factory=threading.Lock)
    _ended: bool = False

    def __post_init__(self) -> None:
        if self.started < 0:
            self.started = self.clock()

    def _observe(self, now: float) -> None:
        if self._mark is None:  # the first completion: rates are measured from here
            self._mark = self._since_first = (now, self.done)
            return
        began, done_then = self._mark
        if now - began >= self.window_s and self.done > done_then:
            sample = (now - began) / (self.done - done_then)
            self._per_item = (
                sample
                if self._per_item is None
                else self.smoothing * sample + (1 - self.smoothing) * self._per_item
            )
            self._mark = (now, self.done)

    def eta(self, now: float) -> float | None:
        """Seconds left at ``now``, or None while too few items are done to say."""
        if self.done < self.eta_after or self._since_first is None or self.done <= 0:
            return None
        per_item = self._per_item
        if per_item is None:  # all within the first window
            first_time, first_done = self._since_first
            if self.done > first_done:  # the mean since the first item
                per_item = (now - first_time) / (self.done - first_done)
            else:  # only the first items: their mean since the start (start-up included)
                per_item = (first_time - self.started) / first_done
        return max(0.0, (self.total - self.done) * per_item)

    def update(self, items: int, rows: int) -> None:
        with self._lock:
            self.done += items
            self.rows += rows
            self.phase = ""  # items run now: their phases (status) say what is going on
            now = self.clock()
            self._observe(now)
            self._draw(now, ticked=False)

    def tick(self, phase: str | None = None) -> None:
        """Draw the line now (a tick: the time goes on even when no item finishes)."""
        with self._lock:
            if phase is not None:
                self.phase = phase
            self._draw(self.clock(), ticked=True)

    def _text(self, now: float) -> str:
        eta = self.eta(now)
        width = 24
        filled = int(width * self.done / max(self.total, 1))
        text = (
            f"{self.label} [{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} "
            f"items, {self.rows} rows, elapsed {_clock(now - self.started)}, "
            f"ETA {'--:--' if eta is None else _clock(eta)}"
        )
        doing = self.status() if self.status is not None else ""
        if doing or self.phase:
            text += f" | {doing or self.phase}"
        return text

    def _draw(self, now: float, *, ticked: bool) -> None:
        if not self.enabled or self._ended:
            return
        finished = self.done >= self.total
        self._ended = finished  # the last line is drawn once; later ticks draw nothing
        if self.stream.isatty():
            text = self._text(now)
            columns = shutil.get_terminal_size((120, 24)).columns
            # one terminal line, so the carriage return redraws it in place
            self.stream.write("\r" + text[: columns - 1].ljust(columns - 1))
            if finished:
                self.stream.write("\n")
        elif finished or (ticked and now - self._last_line >= self.tick_s / 2):
            self.stream.write(self._text(now) + "\n")
            self._last_line = now
        else:
            return
        self.stream.flush()

    @contextmanager
    def ticking(self) -> Iterator[Progress]:
        """Within ``with``, a line at once and then one every ``tick_s`` seconds."""
        stop = threading.Event()

        def run() -> None:
            while True:
                self.tick()
                if stop.wait(self.tick_s):
                    return

        ticker = threading.Thread(target=run, name="progress", daemon=True)
        ticker.start()
        try:
            yield self
        finally:
            stop.set()
            ticker.join(timeout=self.tick_s + 1)


class SetupLine:
    """The run's line before its items start (loading the producer, registering, asking
    what is stored): the first after ``first_s`` (a quick failure's error line stays the
    only line), then every ``tick_s``; on a terminal it is cleared when the setup ends."""

    def __init__(
        self, label: str, stream: TextIO, *, enabled: bool = True, first_s: float = 2.5,
        tick_s: float = 5.0,
    ) -> None:
        self.label, self.stream, self.enabled = label, stream, enabled
        self.first_s, self.tick_s = first_s, tick_s
        self.phase = ""
        self.started = time.monotonic()
        self._stop = threading.Event()
        self._drawn = False
        self._thread: threading.Thread | None = None

    def _draw(self) -> None:
        text = f"{self.label}: {self.phase}, elapsed {_clock(time.monotonic() - self.started)}"
        if self.stream.isatty():
            self.stream.write("\r" + text[: shutil.get_terminal_size((120, 24)).columns - 1])
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
        self._drawn = True

    def start(self, *, terminal_only: bool = False) -> None:
        """Start ticking (once; again is a no-op). ``terminal_only``: only on a terminal,
        where the line is cleared if the setup fails (a log keeps every line it got, and a
        failure there must stay one error line)."""
        if not self.enabled or self._thread is not None:
            return
        if terminal_only and not self.stream.isatty():
            return

        def run() -> None:
            wait = self.first_s
            while not self._stop.wait(wait):
                self._draw()
                wait = self.tick_s

        self._thread = threading.Thread(target=run, name="setup-progress", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=self.tick_s + 1)
        if self._drawn and self.stream.isatty():  # the bar (or an error) takes the line
            self.stream.write("\r" + " " * (shutil.get_terminal_size((120, 24)).columns - 1) + "\r")
            self.stream.flush()


def phase_status(board: PhaseBoard | None, limit: int = 3) -> Callable[[], str]:
    """The running items' phases as a short text: ``ur5e→panda #0: transfer 12 s; ...``."""

    def text() -> str:
        if board is None:
            return ""
        running = board.running()
        shown = [f"{item}: {phase} {seconds:.0f} s" for item, phase, seconds in running[:limit]]
        more = f"; +{len(running) - limit} more" if len(running) > limit else ""
        return "; ".join(shown) + more

    return text


def _key(experiment: str, unit: dict[str, str], replicate: object) -> tuple[object, ...]:
    return WorkItem(experiment, unit, None if replicate is None else str(replicate), 0).key()


def pending_items(client: GateClient, items: Sequence[WorkItem]) -> tuple[list[WorkItem], int]:
    """The items whose (experiment, unit, replicate) the service does not hold yet."""
    stored: set[tuple[object, ...]] = set()
    for experiment in sorted({item.experiment for item in items}):
        for key in client.stored_keys(experiment):
            stored.add(_key(experiment, key["unit"], key["replicate"]))
    todo = [item for item in items if item.key() not in stored]
    return todo, len(items) - len(todo)


def register_experiments(client: GateClient, producer: Producer) -> dict[str, ExperimentInfo]:
    """Make sure the service holds each of the producer's experiments, as specified.

    One the service holds already is only compared (a ``producer`` token may run against
    an experiment an admin registered); a missing one is registered, which needs an
    ``admin`` token.
    """
    held: dict[str, ExperimentInfo] = {}
    for spec in producer.experiments():
        info = client.experiment(spec.name)
        if info is None:
            try:
                client.register_experiment(spec)
            except ServiceRefused as refused:
                if refused.status != 403:
                    raise
                raise ServiceRefused(
                    403,
                    f"experiment {spec.name!r} is not registered yet, and registering one "
                    f"needs an admin token ({refused.detail}); producer tokens run plans "
                    "against experiments an admin registered (gate produce "
                    f"{producer.name} --register-only with an admin token)",
                    f"registering experiment {spec.name}",
                ) from None
            info = client.experiment(spec.name)
            if info is None:  # pragma: no cover - the service just registered it
                raise ServiceRefused(404, "not found after registering it", spec.name)
        elif info.spec != spec:
            raise ServiceRefused(
                409,
                f"the service holds a different spec under the name {spec.name!r} than "
                f"producer {producer.name} {producer.version} makes rows for; register the "
                "changed spec under a new name (e.g. a .v2 suffix)",
                f"experiment {spec.name}",
            )
        held[spec.name] = info
    return held


def record_protocols(
    client: GateClient,
    held: dict[str, ExperimentInfo],
    protocols: dict[str, ExperimentProtocol],
) -> None:
    """Record each experiment's protocol, all compared first so that a run refused on one
    experiment records nothing on the others; the service decides (and refuses) again."""
    for experiment, protocol in sorted(protocols.items()):
        info = held.get(experiment)
        if info is None:
            raise ServiceRefused(
                422,
                f"the plan has items of {experiment!r}, which the producer does not declare",
                f"recording the protocol of {experiment}",
            )
        recorded = info.protocol
        if recorded is not None and recorded.hash != protocol.hash:
            raise ServiceRefused(
                409,
                f"experiment {experiment!r} holds rows of another protocol: "
                f"{recorded.producer} plan {recorded.plan!r} ({recorded.hash[:19]}), not "
                f"{protocol.producer} plan {protocol.plan!r} ({protocol.hash[:19]}); rows of "
                "two protocols never mix: run this plan against its own experiments or "
                "another database",
                f"recording the protocol of {experiment}",
            )
    for experiment, protocol in sorted(protocols.items()):
        client.record_protocol(experiment, protocol)


def register(client: GateClient, producer: Producer, plan: str) -> None:
    """Register the experiments (where needed) and the plan's entities."""
    register_experiments(client, producer)
    for entity in producer.entities(plan):
        client.put_entity(entity)


def item_resources(producer: Producer) -> dict[str, float]:
    """What one item reserves on a cluster: the producer's ``resources()``, else one CPU."""
    declared = getattr(producer, "resources", None)
    return dict(declared()) if callable(declared) else {"num_cpus": 1.0}


def run_producer(
    producer_name: str,
    plan: str,
    client: GateClient,
    *,
    workers: int = 1,
    executor: str = "local",
    ray_address: str | None = None,
    batch_rows: int = 1000,
    flush_seconds: float = 5.0,
    progress: bool = True,
    stream: TextIO | None = None,
    stop: threading.Event | None = None,
    until_decided: UntilDecided | None = None,
) -> RunSummary:
    """Run ``plan`` of a registered producer against a service; returns what happened.

    ``stop`` (set by SIGINT/SIGTERM in the main thread, or by the caller) ends the run
    early: no new item starts, finished items are posted, the summary is ``interrupted``.
    ``until_decided`` is asked before the first item and after each posted batch; once
    it gives a reason (every claim final) no new item starts, finished items are
    posted, and the summary's ``decided`` holds the reason the rest were not run.
    """
    started = time.monotonic()
    stop = stop or threading.Event()
    out = stream or sys.stderr
    setup = SetupLine(f"{producer_name}/{plan}", out, enabled=progress)
    setup.phase = f"loading producer {producer_name}"
    setup.start(terminal_only=True)  # a missing extra fails here: one error line in a log
    try:
        producer = load_producer(producer_name)
        items = list(producer.work(plan))
        protocols = plan_protocols(producer, plan, items)
    except BaseException:
        setup.stop()
        raise
    setup.start()
    run_id = f"{producer.name}-{time.strftime('%Y%m%dT%H%M%S')}-{uuid.uuid4().hex[:6]}"
    counts = _Counts(run_id)
    with StopOnSignals(stop, stream=out) as signals:
        try:
            setup.phase = "registering experiments and entities"
            held = register_experiments(client, producer)
            record_protocols(client, held, protocols)
            for entity in producer.entities(plan):
                client.put_entity(entity)
            setup.phase = "asking the service which items it holds"
            todo, skipped = pending_items(client, items)
        finally:
            setup.stop()
        decided: list[str] = []

        def ask() -> None:
            if until_decided is None or decided or stop.is_set():
                return
            reason = until_decided.check()
            if reason is not None:
                decided.append(reason)
                stop.set()

        if todo:
            ask()
        if todo and not stop.is_set():  # a finished plan needs no executor (nor a cluster)
            bar = Progress(len(todo), f"{producer.name}/{plan}", stream=out, enabled=progress)
            bar.phase = (
                f"starting {workers} worker processes"
                if executor == "local" and workers
                else "starting (items run in this process)"
                if executor == "local"
                else f"{executor}: waiting for the first item"
            )
            # the executor first: one it cannot make (no ray extra) is a one-line error
            # with no bar line before it; a local pool's workers start (and import) after
            runner = make_executor(
                executor, workers, ray_address=ray_address, resources=item_resources(producer)
            )
            bar.status = phase_status(getattr(runner, "phases", None))
            with bar.ticking():
                signals.install()  # after the executor: Ray installs handlers of its own
                try:
                    _post_all(
                        runner.map_unordered(producer_name, todo, stop),
                        client,
                        producer,
                        counts,
                        batch_rows=batch_rows,
                        flush_seconds=flush_seconds,
                        bar=bar,
                        after_batch=ask,
                    )
                finally:
                    runner.close()
    interrupted = stop.is_set() and counts.items < len(todo) and not decided
    return RunSummary(
        producer=producer.name,
        plan=plan,
        run_id=run_id,
        items_total=len(items),
        items_run=counts.items,
        items_skipped=skipped,
        rows_posted=counts.posted,
        inserted=counts.inserted,
        duplicates=counts.duplicates,
        wall_s=time.monotonic() - started,
        interrupted=(signals.signal_name or "stopped") if interrupted else None,
        signum=signals.signum if interrupted else None,
        decided=decided[0] if decided else None,
    )


@dataclass
class _Counts:
    run_id: str
    items: int = 0
    posted: int = 0
    inserted: int = 0
    duplicates: int = 0


def _post_all(
    finished: Iterator[tuple[WorkItem, list[ResultRow]]],
    client: GateClient,
    producer: Producer,
    counts: _Counts,
    *,
    batch_rows: int,
    flush_seconds: float,
    bar: Progress,
    after_batch: Callable[[], None] | None = None,
) -> None:
    """Post the rows of ``finished`` items in batches, each item's rows in one batch;
    ``counts`` is updated after every batch, so it is right even if a post fails."""
    stamp = ProducerInfo(name=producer.name, version=producer.version, run_id=counts.run_id)
    buffers: dict[str, list[ResultRow]] = {}
    buffered_items: dict[str, int] = {}
    last_flush = time.monotonic()

    def flush(experiment: str) -> None:
        rows = buffers.pop(experiment, [])
        n_items = buffered_items.pop(experiment, 0)
        if rows:
            answer = client.post_results(experiment, rows)
            counts.posted += len(rows)
            counts.inserted += answer.inserted
            counts.duplicates += answer.duplicates
        counts.items += n_items
        if rows and after_batch is not None:
            after_batch()

    for item, rows in finished:
        stamped = [r if r.producer else r.model_copy(update={"producer": stamp}) for r in rows]
        buffer = buffers.setdefault(item.experiment, [])
        buffer.extend(stamped)
        buffered_items[item.experiment] = buffered_items.get(item.experiment, 0) + 1
        if len(buffer) >= batch_rows:
            flush(item.experiment)
        elif time.monotonic() - last_flush > flush_seconds:
            # slow items: post what is done, so a killed run loses little
            for experiment in sorted(buffers):
                flush(experiment)
            last_flush = time.monotonic()
        bar.update(1, len(rows))
    for experiment in sorted(buffers):  # the end, or a stop: every finished item is posted
        flush(experiment)
