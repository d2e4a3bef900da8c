"""``embodiment.pairwise.v1``: frozen-core transfer over ordered pairs (paper §4.3).

One item is one ordered pair at one seed: the source's actor cloned from its own
demonstrations, its core frozen under a fresh target encoder and head cloned from the
target's ``n_adapt`` demonstrations, against the same architecture from scratch on the
same demonstrations (``policies.transfer``). The campaign (§4.1) and the same-body
control (§4.6) compute their rows with the same function.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import Any

from schemas import ExperimentSpec

from ..policies import transfer
from ..sim.robots import get_robot
from . import KIND, SUCCESS, Triple

NAME = "embodiment.pairwise.v1"
COVARIATES: dict[str, str] = {
    "distance": "real",
    "class_match": "bool",
    "source_class": "category",
    "target_class": "category",
}


def pair_spec(
    name: str, description: str, covariates: Mapping[str, str] = COVARIATES
) -> ExperimentSpec:
    """An experiment over ordered (source, target) pairs with a seed replicate and the
    pairwise measures (the 812 pairs, the campaign, the same-body control)."""
    spec: dict[str, Any] = {
        "name": name,
        "description": description,
        "unit_keys": ["source", "target"],
        "replicate_key": "seed",
        "measures": {
            "success_transfer": SUCCESS,
            "success_scratch": SUCCESS,
            "transfer_gain": {"type": "real"},
            "n_eval": {"type": "count"},
        },
        "covariates": dict(covariates),
        "entities": {"source": KIND, "target": KIND},
    }
    return ExperimentSpec.model_validate(spec)


SPEC = pair_spec(NAME, "frozen-core BC transfer over ordered cross-morphology pairs")


def ordered_pair_items(
    bodies: Sequence[str], seeds: Sequence[int], budget: dict[str, Any]
) -> list[Triple]:
    """Every ordered pair of distinct bodies at every seed, by seed, source, target
    (consecutive items share a source, whose training is cached per process): the work
    of the campaign and of the locomotion experiment."""
    return [
        ({"source": s, "target": t}, seed, {"budget": budget})
        for seed in seeds
        for s, t in itertools.permutations(bodies, 2)
    ]


def restart_successes(
    source: str,
    target: str,
    seed: int,
    budget: transfer.Budget = transfer.FULL,
    task: str = "reach",
) -> tuple[list[float], list[float]]:
    """Transfer and scratch success of each of ``budget.restarts`` adaptation restarts:
    restart r draws the target's demonstrations, encoder/head, batches and scratch core
    anew (``transfer.restart_purpose``; restart 0 is the one-restart item), under the one
    source actor of (source, seed), on the (target, seed) evaluation goals."""
    source, target = get_robot(source).name, get_robot(target).name
    transfer.check_seed(seed)
    goals = transfer.evaluation_goals(target, seed, budget.n_eval, task)
    source_params = transfer.train_source(source, seed, budget, task)
    trans, scratch = [], []
    for r in range(budget.restarts):
        moved = transfer.transfer(source_params, target, seed, budget=budget, task=task, restart=r)
        trans.append(transfer.evaluate(moved, target, goals, task=task, frame=budget.task_frame))
        scratch.append(transfer.scratch_success(target, seed, budget, None, task, r))
    return trans, scratch


def pairwise_item(
    source: str,
    target: str,
    seed: int,
    budget: transfer.Budget = transfer.FULL,
    task: str = "reach",
) -> dict[str, float | int]:
    """One ordered pair of the 812-pair suite at one seed (on ``task``, a
    ``tasks.family`` name: the locomotion experiment runs the very same arms).

    ``success_scratch`` is the target's own: identical for every source at a seed.
    With ``budget.restarts`` = K > 1 both successes are the means over K restarts of the
    adaptation under the one source (``restart_successes``).
    """
    trans, scratch = restart_successes(source, target, seed, budget, task)
    success_transfer = sum(trans) / len(trans)
    success_scratch = sum(scratch) / len(scratch)
    return {
        "success_transfer": success_transfer,
        "success_scratch": success_scratch,
        "transfer_gain": success_transfer - success_scratch,
        "n_eval": budget.n_eval,
    }
