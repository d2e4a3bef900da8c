"""The protocol of a run: what determines an experiment's rows besides each item's key.

The service records the first protocol of every experiment and refuses another one, so
the rows of two plans with different budgets or generative models never mix (a
``planted`` run after a ``null`` one is refused instead of reporting "0 items run").

A producer may declare its protocols with ``protocol(plan) -> {experiment: determinants}``
(JSON objects: a task version, a budget, a model's parameters). Without it, the
determinants are the producer's version and the distinct ``params`` of the plan's items
of that experiment, which is right whenever ``params`` holds exactly what the rows
depend on.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence
from typing import Any

from schemas import canonical_json
from schemas.experiments import ExperimentProtocol

from .base import Producer, WorkItem

_MAX_PLAN_LABEL = 1_000


def protocol_hash(producer: str, determinants: Mapping[str, Any]) -> str:
    text = canonical_json({"producer": producer, "determinants": dict(determinants)})
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


def default_determinants(
    producer: Producer, items: Sequence[WorkItem]
) -> dict[str, dict[str, Any]]:
    """``{experiment: {version, params}}`` from the items' distinct ``params``."""
    params: dict[str, set[str]] = {}
    for item in items:
        params.setdefault(item.experiment, set()).add(canonical_json(item.params))
    return {
        experiment: {"version": producer.version, "params": sorted(texts)}
        for experiment, texts in params.items()
    }


def plan_protocols(
    producer: Producer, plan: str, items: Sequence[WorkItem]
) -> dict[str, ExperimentProtocol]:
    """The protocol of every experiment that ``items`` (the plan's work) posts rows to."""
    declared = getattr(producer, "protocol", None)
    determinants: Mapping[str, Mapping[str, Any]] = (
        declared(plan) if callable(declared) else default_determinants(producer, items)
    )
    label = plan if len(plan) <= _MAX_PLAN_LABEL else "..." + plan[-(_MAX_PLAN_LABEL - 3) :]
    out: dict[str, ExperimentProtocol] = {}
    for experiment in sorted({item.experiment for item in items}):
        if experiment not in determinants:
            raise ValueError(
                f"producer {producer.name!r} declares no protocol for experiment {experiment!r}"
            )
        values = dict(determinants[experiment])
        out[experiment] = ExperimentProtocol(
            producer=producer.name,
            plan=label,
            hash=protocol_hash(producer.name, values),
            determinants=values,
        )
    return out
