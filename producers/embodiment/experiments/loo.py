"""``embodiment.loo.v1``: the leave-one-morphology-out oracle (paper §4.2).

One item is one held-out body at one seed: the conditioned core pretrained on the other
bodies (``policies.transfer.pretrain_conditioned``), frozen under a fresh encoder and
head adapted on the held-out body, against the conditioned architecture from scratch.
The diversity grid (§4.4) computes its rows with the same function.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ..policies import transfer
from ..sim.robots import ROBOT_NAMES, get_robot


def loo_item(
    target: str,
    seed: int,
    budget: transfer.Budget,
    features: Mapping[str, Any],
    *,
    sources: Sequence[str] | None = None,
    demos_per_source: int | None = None,
) -> dict[str, float | int]:
    """Leave-one-morphology-out: pretrain the conditioned core on ``sources`` (default: the
    other 28 bodies), adapt a fresh encoder/head on the held-out ``target`` with the core
    frozen, and compare with the conditioned architecture trained from scratch on the same
    ``n_adapt`` demonstrations. ``features`` maps each body to its normalised 13-vector.

    ``demos_per_source`` (default ``budget.loo_demos_per_body``) is each source's
    demonstration count (the diversity grid varies it); it leaves the budget, and so the
    cached scratch arm of the target, unchanged.
    """
    if demos_per_source is not None and (
        not isinstance(demos_per_source, int)
        or isinstance(demos_per_source, bool)
        or demos_per_source < 1
    ):
        raise ValueError(f"demos_per_source: must be a positive integer, got {demos_per_source!r}")
    target = get_robot(target).name
    transfer.check_seed(seed)
    pool = (
        [s for s in ROBOT_NAMES if s != target]
        if sources is None
        else [get_robot(s).name for s in sources]
    )
    if target in pool or not pool:
        raise ValueError(
            f"sources: need at least one body other than the target {target!r}, got {pool}"
        )
    missing = sorted({target, *pool} - set(features))
    if missing:
        raise ValueError(f"features: no vector for {missing}")
    f_target = transfer.check_features(features[target])
    goals = transfer.evaluation_goals(target, seed, budget.n_eval)
    pretrained = transfer.pretrain_conditioned(
        pool, seed, budget, features, target, demos_per_source
    )
    core = {"trunk": pretrained["trunk"], "embedding": pretrained["embedding"]}
    fewshot = transfer.transfer(core, target, seed, budget=budget, features=f_target)
    success_fewshot = transfer.evaluate(fewshot, target, goals, features=f_target)
    success_scratch = transfer.scratch_success(target, seed, budget, tuple(f_target.tolist()))
    return {
        "success_fewshot": success_fewshot,
        "success_scratch": success_scratch,
        "transfer_gain": success_fewshot - success_scratch,
        "n_eval": budget.n_eval,
    }
