"""The producer runner: register, resume, execute, post, report (DESIGN §8).

Simulation code never sees HTTP: producers return rows, the runner posts them. An
item's rows are always posted together, so a run killed at any moment leaves whole
items or nothing of them, and running the same plan again skips every stored key.
"""

from __future__ import annotations

import sys
import time
import uuid
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TextIO

from schemas import ProducerInfo, ResultRow

from .base import Producer, WorkItem
from .client import GateClient
from .executors import make_executor
from .registry import load_producer


@dataclass(frozen=True)
class RunSummary:
    producer: str
    plan: str
    run_id: str
    items_total: int
    items_run: int
    items_skipped: int
    rows_posted: int
    inserted: int
    duplicates: int
    wall_s: float

    def line(self) -> str:
        return (
            f"{self.producer} plan {self.plan}: {self.items_run} items run, "
            f"{self.items_skipped} skipped (already stored), {self.rows_posted} rows posted "
            f"({self.inserted} inserted, {self.duplicates} duplicates) in {self.wall_s:.1f} s"
        )


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


@dataclass
class Progress:
    """A one-line progress bar with an ETA on a terminal; periodic lines otherwise."""

    total: int
    label: str
    stream: TextIO = field(default_factory=lambda: sys.stderr)
    enabled: bool = True
    started: float = field(default_factory=time.monotonic)
    done: int = 0
    rows: int = 0
    _last_line: float = 0.0

    def update(self, items: int, rows: int) -> None:
        self.done += items
        self.rows += rows
        if not self.enabled:
            return
        elapsed = time.monotonic() - self.started
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else 0.0
        width = 24
        filled = int(width * self.done / max(self.total, 1))
        text = (
            f"{self.label} [{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} "
            f"items, {self.rows} rows, elapsed {_clock(elapsed)}, ETA {_clock(eta)}"
        )
        if self.stream.isatty():
            self.stream.write("\r" + text)
            if self.done >= self.total:
                self.stream.write("\n")
        elif self.done >= self.total or time.monotonic() - self._last_line > 10:
            self.stream.write(text + "\n")
            self._last_line = time.monotonic()
        self.stream.flush()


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


def register(client: GateClient, producer: Producer, plan: str) -> None:
    for spec in producer.experiments():
        client.register_experiment(spec)
    for entity in producer.entities(plan):
        client.put_entity(entity)


def run_producer(
    producer_name: str,
    plan: str,
    client: GateClient,
    *,
    workers: int = 1,
    executor: str = "local",
    batch_rows: int = 1000,
    flush_seconds: float = 5.0,
    progress: bool = True,
    stream: TextIO | None = None,
) -> RunSummary:
    """Run ``plan`` of a registered producer against a service; returns what happened."""
    started = time.monotonic()
    producer = load_producer(producer_name)
    items = list(producer.work(plan))
    register(client, producer, plan)
    todo, skipped = pending_items(client, items)
    run_id = f"{producer.name}-{time.strftime('%Y%m%dT%H%M%S')}-{uuid.uuid4().hex[:6]}"
    stamp = ProducerInfo(name=producer.name, version=producer.version, run_id=run_id)
    buffers: dict[str, list[ResultRow]] = {}
    posted = inserted = duplicates = 0
    last_flush = time.monotonic()
    bar = Progress(
        len(todo), f"{producer.name}/{plan}", stream=stream or sys.stderr, enabled=progress
    )

    def flush(experiment: str) -> None:
        nonlocal posted, inserted, duplicates
        rows = buffers.pop(experiment, [])
        if rows:
            answer = client.post_results(experiment, rows)
            posted += len(rows)
            inserted += answer.inserted
            duplicates += answer.duplicates

    runner = make_executor(executor, workers)
    try:
        for item, rows in runner.map_unordered(producer_name, todo):
            stamped = [r if r.producer else r.model_copy(update={"producer": stamp}) for r in rows]
            buffer = buffers.setdefault(item.experiment, [])
            buffer.extend(stamped)
            if len(buffer) >= batch_rows:
                flush(item.experiment)
            elif time.monotonic() - last_flush > flush_seconds:
                # slow items: post what is done, so a killed run loses little
                for experiment in sorted(buffers):
                    flush(experiment)
                last_flush = time.monotonic()
            bar.update(1, len(rows))
        for experiment in sorted(buffers):
            flush(experiment)
    finally:
        runner.close()
    return RunSummary(
        producer=producer.name,
        plan=plan,
        run_id=run_id,
        items_total=len(items),
        items_run=len(todo),
        items_skipped=skipped,
        rows_posted=posted,
        inserted=inserted,
        duplicates=duplicates,
        wall_s=time.monotonic() - started,
    )
