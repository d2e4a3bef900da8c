"""``embodiment.diversity.v1``: source diversity at fixed volume (paper §4.4, Table 3).

A held-out target body is few-shot adapted (``n_adapt`` 20 demonstrations, the core
frozen) on top of a conditioned core pretrained on k source bodies with
``episodes_per_source`` demonstrations each (the leave-one-out machinery,
``loo.loo_item`` with ``sources`` and ``demos_per_source``), and compared with
the conditioned architecture trained from scratch on the same 20 demonstrations.

Designs (one unit per ``(target, design, k, episodes_per_source)``, seeds replicate):

- ``controlled``: a total source budget T split evenly across k sources,
  ``episodes_per_source = T / k`` (T = 60: 60 x 1, 20 x 3, 10 x 6), so k changes and the
  volume does not; ``total_episodes = k * episodes_per_source = T``.
- ``uncontrolled``: a fixed ``episodes_per_source`` (20) for every k, so the volume
  grows with k (totals 20, 60, 120) and ``T`` is that total.

The covariate ``t`` is the paper's T (names are lower-case on the wire): the total source
budget of the cell, equal to the measure ``total_episodes`` in both designs.

Source sets: for each (target, seed), one permutation of the suite's other 28 bodies (in
``ROBOT_NAMES`` order) drawn by ``numpy.random.default_rng(_seed("diversity-sources",
target, seed))``; the k sources of every cell are its first k, so the sets are nested
(the 1-source set is inside the 3-source set, which is inside the 6-source set) and equal
across designs and totals at that (target, seed). ``source_order`` gives the
permutation; data/README.md lists the sets of the committed run.

Everything else is keyed as in leave-one-out: the core's init and minibatches by
(target, seed), a source's demonstrations by (source, seed, count), the target's
adaptation demonstrations, evaluation goals and fresh encoder/head by (target, seed).
The cells of one (target, seed) thus share their random numbers and differ only in the
sources and their demonstration counts; a controlled and an uncontrolled cell with the
same k and episodes_per_source (T = 60, k = 3; T = 120, k = 6) compute the same row.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from schemas import ExperimentSpec

from ..policies import transfer
from ..sim.robots import ROBOT_NAMES, get_robot
from . import KIND, SUCCESS, Triple, loo

NAME = "embodiment.diversity.v1"
CONTROLLED, UNCONTROLLED = "controlled", "uncontrolled"
SOURCE_RULE = (
    "diversity-sources.v1: numpy default_rng(_seed('diversity-sources', target, seed))"
    ".permutation of the other bodies in ROBOT_NAMES order; the k sources are its first k"
)

SPEC = ExperimentSpec.model_validate(
    {
        "name": NAME,
        "description": "source diversity at fixed volume (paper 4.4): a conditioned core "
        "pretrained on k source bodies (total source episodes T = k x episodes_per_source), "
        "few-shot adaptation on the held-out target, against scratch on the same demonstrations",
        "unit_keys": ["target", "design", "k", "episodes_per_source"],
        "replicate_key": "seed",
        "measures": {
            "success_fewshot": SUCCESS,
            "success_scratch": SUCCESS,
            "transfer_gain": {"type": "real"},
            "n_eval": {"type": "count"},
            "total_episodes": {"type": "count"},
        },
        "covariates": {"target_class": "category", "t": "real"},
        "entities": {"target": KIND},
    }
)


@dataclass(frozen=True)
class Cell:
    """One column of the grid: a design, k sources, episodes per source, and its seeds."""

    design: str
    k: int
    episodes_per_source: int
    seeds: tuple[int, ...]

    @property
    def total_episodes(self) -> int:
        return self.k * self.episodes_per_source


@dataclass(frozen=True)
class Grid:
    cells: tuple[Cell, ...]


def source_order(target: str, seed: int) -> tuple[str, ...]:
    """The (target, seed) permutation of the other bodies; k sources are its first k."""
    target = get_robot(target).name
    others = [b for b in ROBOT_NAMES if b != target]
    rng = np.random.default_rng(transfer.purpose_seed("diversity-sources", target, seed))
    return tuple(others[int(i)] for i in rng.permutation(len(others)))


def sources(target: str, seed: int, k: int) -> tuple[str, ...]:
    order = source_order(target, seed)
    if not 1 <= k <= len(order):
        raise ValueError(f"k: must be in 1..{len(order)}, got {k}")
    return order[:k]


def _ints(where: str, value: Any, *, positive: bool = False) -> tuple[int, ...]:
    ok = (
        isinstance(value, list)
        and value
        and all(
            isinstance(v, int) and not isinstance(v, bool) and v >= (1 if positive else 0)
            for v in value
        )
    )
    if not ok:
        kind = "positive" if positive else "non-negative"
        raise ValueError(f"{where}: expected a non-empty list of {kind} ints, got {value!r}")
    if len(set(value)) != len(value):
        raise ValueError(f"{where}: listed twice in {value}")
    return tuple(value)


def _fields(where: str, value: Any, allowed: set[str]) -> Mapping[str, Any]:
    if not isinstance(value, Mapping) or set(value) - allowed or not set(value):
        raise ValueError(f"{where}: expected an object with fields among {sorted(allowed)}")
    missing = sorted(allowed - set(value))
    if missing:
        raise ValueError(f"{where}: missing {missing}")
    return value


def parse_grid(spec: Any) -> Grid:
    """The plan's ``experiments.diversity`` section::

    {"controlled": {"totals": [30, 60, 120], "k": [1, 3, 6],
                    "seeds": {"30": [0, 1], "60": [0, 1, 2], "120": [0, 1]}},
     "uncontrolled": {"episodes_per_source": 20, "k": [1, 3, 6], "seeds": [0, 1, 2]}}

    Either design may be left out. Raises ``ValueError`` naming the bad field.
    """
    where = "experiments.diversity"
    if not isinstance(spec, Mapping) or not spec or set(spec) - {CONTROLLED, UNCONTROLLED}:
        raise ValueError(f"{where}: expected an object with {CONTROLLED!r} and/or {UNCONTROLLED!r}")
    cells: list[Cell] = []
    if CONTROLLED in spec:
        w = f"{where}.{CONTROLLED}"
        c = _fields(w, spec[CONTROLLED], {"totals", "k", "seeds"})
        totals, ks = (
            _ints(f"{w}.totals", c["totals"], positive=True),
            _ints(f"{w}.k", c["k"], positive=True),
        )
        seeds = c["seeds"]
        if not isinstance(seeds, Mapping) or set(seeds) != {str(t) for t in totals}:
            raise ValueError(
                f"{w}.seeds: expected one seed list per total {list(totals)}, keyed by the total"
            )
        for total in totals:
            per_total = _ints(f"{w}.seeds.{total}", seeds[str(total)])
            for k in ks:
                if total % k:
                    raise ValueError(f"{w}: total {total} does not split evenly across k = {k}")
                cells.append(Cell(CONTROLLED, k, total // k, per_total))
    if UNCONTROLLED in spec:
        w = f"{where}.{UNCONTROLLED}"
        u = _fields(w, spec[UNCONTROLLED], {"episodes_per_source", "k", "seeds"})
        per_source = u["episodes_per_source"]
        if not isinstance(per_source, int) or isinstance(per_source, bool) or per_source < 1:
            raise ValueError(
                f"{w}.episodes_per_source: expected a positive int, got {per_source!r}"
            )
        seeds_u = _ints(f"{w}.seeds", u["seeds"])
        cells += [
            Cell(UNCONTROLLED, k, per_source, seeds_u)
            for k in _ints(f"{w}.k", u["k"], positive=True)
        ]
    for cell in cells:
        if cell.k > len(ROBOT_NAMES) - 1:
            raise ValueError(
                f"{where}: k = {cell.k} exceeds the {len(ROBOT_NAMES) - 1} other bodies"
            )
    return Grid(tuple(cells))


def items(targets: Sequence[str], grid: Grid, budget: dict[str, Any]) -> list[Triple]:
    """One item per (target, seed, cell), by target, then seed, then cell: consecutive items
    share a (target, seed), whose scratch arm and adaptation data are cached per process."""
    seeds = sorted({s for cell in grid.cells for s in cell.seeds})
    out: list[Triple] = []
    for target in targets:
        for seed in seeds:
            for cell in grid.cells:
                if seed not in cell.seeds:
                    continue
                unit = {
                    "target": target,
                    "design": cell.design,
                    "k": str(cell.k),
                    "episodes_per_source": str(cell.episodes_per_source),
                }
                params = {"budget": budget, "sources": list(sources(target, seed, cell.k))}
                out.append((unit, seed, params))
    return out


def measures(
    unit: Mapping[str, str],
    seed: int,
    budget: transfer.Budget,
    features: Mapping[str, Any],
    chosen: Sequence[str],
) -> dict[str, float | int]:
    """The item's measures; ``chosen`` are its sources (checked against the rule)."""
    k, per_source = int(unit["k"]), int(unit["episodes_per_source"])
    expected = sources(unit["target"], seed, k)
    if tuple(chosen) != expected:
        raise ValueError(f"sources: {list(chosen)} are not the rule's first {k}: {list(expected)}")
    out = loo.loo_item(
        unit["target"], seed, budget, features, sources=expected, demos_per_source=per_source
    )
    return {**out, "total_episodes": k * per_source}


def covariates(unit: Mapping[str, str]) -> dict[str, Any]:
    return {
        "target_class": get_robot(unit["target"]).robot_class,
        "t": float(int(unit["k"]) * int(unit["episodes_per_source"])),
    }
