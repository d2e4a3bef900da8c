"""``embodiment.pairwise.v1``: frozen-core transfer over ordered pairs (paper §4.3).

One item is one ordered pair at one seed: the source's actor cloned from its own
demonstrations, its core frozen under a fresh target encoder and head cloned from the
target's ``n_adapt`` demonstrations, against the same architecture from scratch on the
same demonstrations (``policies.transfer``). The campaign (§4.1) and the same-body
control (§4.6) compute their rows with the same function.
"""

from __future__ import annotations

from ..policies import transfer
from ..sim.robots import get_robot


def pairwise_item(
    source: str, target: str, seed: int, budget: transfer.Budget = transfer.FULL
) -> dict[str, float | int]:
    """One ordered pair of the 812-pair suite at one seed.

    ``success_scratch`` is the target's own: identical for every source at a seed.
    """
    source, target = get_robot(source).name, get_robot(target).name
    transfer.check_seed(seed)
    goals = transfer.evaluation_goals(target, seed, budget.n_eval)
    moved = transfer.transfer(
        transfer.train_source(source, seed, budget), target, seed, budget=budget
    )
    success_transfer = transfer.evaluate(moved, target, goals)
    success_scratch = transfer.scratch_success(target, seed, budget, None)
    return {
        "success_transfer": success_transfer,
        "success_scratch": success_scratch,
        "transfer_gain": success_transfer - success_scratch,
        "n_eval": budget.n_eval,
    }
