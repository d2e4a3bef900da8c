"""The producer protocol (DESIGN §8).

A producer is a plain object the runner drives. Simulation code lives behind
``run(item)``, which executes in a worker process and returns wire rows; it
never talks HTTP. The runner (``producers.runner``) does registration,
resume, execution and posting.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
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

    def label(self) -> str:
        """A short name for progress lines: the unit's values, then the replicate."""
        unit = "\u2192".join(self.unit.values())
        return unit if self.replicate is None else f"{unit} #{self.replicate}"


# --- phases: what the item running in this process is doing, for the progress bar -------

#: Receives (item label, phase); "" as the phase: the item is done. Set in a worker.
PhaseSink = Callable[[str, str], None]
_PHASES: dict[str, Any] = {"sink": None, "item": ""}


def set_phase_sink(sink: PhaseSink | None) -> None:
    """Where `report_phase` goes in this process (a runner's worker sets it)."""
    _PHASES["sink"] = sink


def begin_item(label: str) -> None:
    """The item `label` starts in this process (the runner's `run_item` says so)."""
    _PHASES["item"] = label
    report_phase("running")


def end_item() -> None:
    report_phase("")
    _PHASES["item"] = ""


def report_phase(name: str) -> None:
    """Say which phase the running item is in (``demos``, ``transfer``, ...): the runner's
    progress bar shows it, so a long item is seen moving. A no-op outside a runner, and
    never part of a result."""
    sink = _PHASES["sink"]
    if sink is not None:
        try:
            sink(_PHASES["item"], name)
        except Exception:  # noqa: BLE001 - progress must never fail an item
            pass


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
