"""The claim kinds: ``kind`` -> the module that validates and evaluates it.

A kind is one module (`ClaimKind`); adding one is that module plus a line in
`KINDS` (and its spec in `schemas.claims.ClaimSpec`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol

from schemas import ExperimentSpec
from schemas.claims import ClaimBase

from . import (
    association,
    beats_baseline,
    best_of,
    contrast,
    flatness,
    overdispersion,
    variance_components,
)
from .base import ClaimData, Evaluation, Report


class ClaimKind(Protocol):
    """What a kind's module provides. Each takes its own spec class (`spec: Any` here).

    Attributes:
        NEEDS_ROWS: evaluation reads the raw replicate rows (`ClaimData.rows`),
            not only the collapsed unit table.
    """

    NEEDS_ROWS: bool

    def validate(self, spec: Any, experiment: ExperimentSpec, unit: tuple[str, ...], /) -> None:
        """Registration-time checks of the kind's own fields (after the shared ones,
        `checks.common`, which gave `unit`); raises `ClaimRefused` naming the field."""
        ...

    def evaluate(self, spec: Any, data: ClaimData, report: Report, /) -> Evaluation:
        """Fill `report` and return `report.build(verdict, reason)`; raise `Inconclusive`
        where the data cannot decide (the report so far is kept)."""
        ...


KINDS: Mapping[str, ClaimKind] = {
    "beats_baseline": beats_baseline,
    "association": association,
    "best_of": best_of,
    "contrast": contrast,
    "flatness": flatness,
    "overdispersion": overdispersion,
    "variance_components": variance_components,
}


def kind_of(spec: ClaimBase) -> ClaimKind:
    """The module of a spec's kind (every member of `ClaimSpec` has one)."""
    kind: str = getattr(spec, "kind")  # noqa: B009 - ClaimBase itself declares no kind
    return KINDS[kind]
