"""``embodiment.graphpolicy.v1``: the equivariant graph policy under leave-one-morphology-out
(paper §4.7, Figure 3c-d).

The 13 fixed-base arms (``ARMS``: the suite's class "arm" without ``stanford_tidybot``,
whose arm rides a wheeled base). One item is one held-out arm at one seed: a single
weight set of ``policies.graph`` is behaviour-cloned on the other 12 arms at once (every
minibatch mixes them), then run zero-shot on the held-out arm's reach task, which it has
never seen. The per-morphology baseline (the frozen-core policy) has no encoder or head
for an unseen body, so its zero-shot success is exactly 0; it is recorded beside as the
measure ``success_baseline``.

Sizes, from the campaign's ``Budget`` (the multi-source fields of leave-one-out
pretraining): ``loo_demos_per_body`` source-role demonstrations of each training arm
(``transfer.demonstrations``, DART-perturbed, clean labels), ``loo_batch_per_body``
samples of each arm per Adam step, ``loo_steps * STEPS_FRACTION`` Adam steps at a peak
step size of ``LEARNING_RATE`` (1e-2, cosine-decayed; not the budget's 3e-3, at which this
network underfits in these steps: a final loss of 0.0028 against 0.0007 at 1,500 steps on
the 12 arms without ur5e), ``n_eval`` evaluation episodes on
``transfer.evaluation_goals(heldout, seed, n_eval)``. At ``full`` that is 30
demonstrations per arm, 32 x 12 samples per step, 1,500 steps, 50 episodes. A graph step
pushes 12 bodies x 8 nodes through three message rounds, so half the frozen-core's
pretraining steps keep the 39 items near 20 minutes on one core (see the report).

Keys: the weights' init by ``("graph-init", heldout, seed)``, the minibatches by
``("graph-batches", heldout, seed)``; the demonstrations by (arm, seed) and the goals by
(heldout, seed), as everywhere, so the items of one seed share their training data.

Covariates: ``mean_distance`` and ``nn_distance``, the held-out arm's mean and nearest
Euclidean distance to the 12 training arms in the suite-normalised 13-feature space (the
pairwise experiment's distance), and ``target_class``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import jax
import numpy as np

from schemas import ExperimentSpec

from ..policies import graph, transfer
from ..sim.robots import ROBOTS, get_robot
from . import KIND, SUCCESS, Triple

NAME = "embodiment.graphpolicy.v1"
WHEELED_ARM = "stanford_tidybot"
ARMS: tuple[str, ...] = tuple(
    r.name for r in ROBOTS if r.robot_class == "arm" and r.name != WHEELED_ARM
)
STEPS_FRACTION = 0.5  # of ``budget.loo_steps`` (module docstring)
LEARNING_RATE = 1e-2  # peak Adam step size (module docstring)
CONFIG = graph.GraphConfig()

SPEC = ExperimentSpec.model_validate(
    {
        "name": NAME,
        "description": "equivariant graph policy (paper 4.7): one message-passing weight set "
        "over the kinematic tree, cloned on 12 fixed-base arms, zero-shot on the held-out "
        "13th, beside the per-morphology baseline (no encoder for an unseen body: 0)",
        "unit_keys": ["heldout"],
        "replicate_key": "seed",
        "measures": {
            "success_zero_shot": SUCCESS,
            "success_baseline": SUCCESS,
            "n_eval": {"type": "count"},
        },
        "covariates": {
            "mean_distance": "real",
            "nn_distance": "real",
            "target_class": "category",
        },
        "entities": {"heldout": KIND},
    }
)


def _arms(bodies: Sequence[str]) -> list[str]:
    names = [get_robot(b).name for b in bodies]
    other = sorted(set(names) - set(ARMS))
    if other:
        raise ValueError(f"bodies: {other} are not fixed-base arms; the arms are {list(ARMS)}")
    if len(names) < 2:
        raise ValueError(f"bodies: leave-one-out needs at least 2 arms, got {names}")
    return names


def training_arms(heldout: str, bodies: Sequence[str] = ARMS) -> list[str]:
    """The arms a held-out arm's policy is cloned on: the others of ``bodies``."""
    heldout = get_robot(heldout).name
    arms = _arms(bodies)
    if heldout not in arms:
        raise ValueError(f"heldout: {heldout!r} is not among the arms {arms}")
    return [a for a in arms if a != heldout]


def items(bodies: Sequence[str], seeds: Sequence[int], budget: dict[str, Any]) -> list[Triple]:
    """One item per (seed, held-out arm), by seed then arm: consecutive items share a seed
    and so the training arms' demonstrations (cached per process)."""
    arms = _arms(bodies)
    return [
        ({"heldout": h}, seed, {"budget": budget, "sources": training_arms(h, arms)})
        for seed in seeds
        for h in arms
    ]


def protocol() -> dict[str, Any]:
    """What besides the budget fixes this experiment's rows: the network's sizes and the
    training schedule (recorded in the experiment's protocol, so a change never mixes rows)."""
    return {
        "graph": dataclasses.asdict(CONFIG),
        "steps_fraction": STEPS_FRACTION,
        "learning_rate": LEARNING_RATE,
    }


def train_config(budget: transfer.Budget) -> graph.TrainConfig:
    steps = max(1, int(budget.loo_steps * STEPS_FRACTION))
    return graph.TrainConfig(steps, budget.loo_batch_per_body, LEARNING_RATE)


def train_pooled(
    sources: Sequence[str], seed: int, budget: transfer.Budget, heldout: str
) -> graph.Params:
    """One graph-policy weight set cloned on every arm of ``sources`` at once."""
    datasets = [
        transfer.demonstrations(s, seed, budget.loo_demos_per_body, "source", budget.demo_noise)
        for s in sources
    ]
    with transfer.timed_phase("graph_train"):
        params = graph.init_params(transfer.purpose_key("graph-init", heldout, seed), CONFIG)
        out, _ = graph.behaviour_clone(
            params,
            [graph.graph_of(s) for s in sources],
            datasets,
            transfer.purpose_key("graph-batches", heldout, seed),
            train_config(budget),
        )
        return jax.block_until_ready(out)


def measures(
    unit: Mapping[str, str], seed: int, budget: transfer.Budget, sources: Sequence[str]
) -> dict[str, float | int]:
    """Zero-shot success of the pooled graph policy on the held-out arm; ``sources`` are
    its training arms (every fixed-base arm but the held-out one, checked)."""
    heldout = get_robot(unit["heldout"]).name
    transfer.check_seed(seed)
    chosen = [get_robot(s).name for s in sources]
    if heldout in chosen or set(chosen) - set(ARMS) or not chosen:
        raise ValueError(
            f"sources: expected fixed-base arms other than {heldout!r}, got {list(sources)}"
        )
    params = train_pooled(chosen, seed, budget, heldout)
    goals = transfer.evaluation_goals(heldout, seed, budget.n_eval)
    with transfer.timed_phase("evaluate"):
        success = graph.evaluate(params, heldout, goals)
    return {"success_zero_shot": success, "success_baseline": 0.0, "n_eval": budget.n_eval}


def covariates(
    unit: Mapping[str, str], sources: Sequence[str], features: Mapping[str, Any]
) -> dict[str, Any]:
    """``features`` maps each arm to its suite-normalised 13-vector (``producer.normalised``)."""
    heldout = get_robot(unit["heldout"]).name
    target = np.asarray(features[heldout], dtype=float)
    dist = [float(np.linalg.norm(np.asarray(features[s], dtype=float) - target)) for s in sources]
    if not dist:
        raise ValueError("sources: need at least one training arm")
    return {
        "mean_distance": round(float(np.mean(dist)), 9),
        "nn_distance": round(float(np.min(dist)), 9),
        "target_class": get_robot(heldout).robot_class,
    }
