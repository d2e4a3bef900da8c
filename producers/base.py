"""The producer protocol (DESIGN §8).

A producer is a plain object the runner drives. Simulation code lives behind
``run(item)``, which executes in a worker process and returns wire rows; it
never talks HTTP. The runner (``producers.runner``) does registration,
resume, execution and posting.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from schemas import Entity, ExperimentSpec, ResultRow


@dataclass(frozen=True)
class WorkItem:
    """One unit of work: an experiment, one unit key and one replicate.

    ``params`` must be JSON-serialisable (it crosses process boundaries and
    may be sent to a remote executor). The item's ``seed`` makes ``run``
    deterministic.
    """

    experiment: str
    unit: dict[str, str]
    replicate: int | str | None
    seed: int
    params: dict[str, Any] = field(default_factory=dict)

    def key(self) -> tuple[str, tuple[tuple[str, str], ...], str | None]:
        rep = None if self.replicate is None else str(self.replicate)
        return (self.experiment, tuple(sorted(self.unit.items())), rep)


@runtime_checkable
class Producer(Protocol):
    name: str
    version: str

    def experiments(self) -> Sequence[ExperimentSpec]: ...

    def entities(self, plan: str) -> Sequence[Entity]:
        """The entities the plan's units name (a plan may use only some bodies)."""
        ...

    def plans(self) -> Sequence[str]:
        """Names of the plans ``work`` accepts."""
        ...

    def work(self, plan: str) -> Sequence[WorkItem]: ...

    def run(self, item: WorkItem) -> list[ResultRow]: ...


class UnknownPlan(ValueError):
    """Raised by ``Producer.work`` for a plan it does not know."""
