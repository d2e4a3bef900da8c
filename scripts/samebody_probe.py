"""Decide the transfer path on the positive control only (docs/policy.md, issue 22).

Runs the arm task's same-body control items (``experiments.samebody_arm``: the nine
ordered pairs of ur5e, ur10e, panda, X -> X included) at the given seeds and budget,
here, in order, and prints each row and per seed the same-body bonus (mean same-body
gain minus mean cross-body gain). Decision runs use seeds outside the committed
control's 0-9, so the frozen choice is not fitted to the rows the gate then checks.

    python scripts/samebody_probe.py --seeds 100 101 102 --budget '{"n_adapt": 5}'

``--no-frame`` runs the variant whose trunk does not read the task frame (the old
architecture on the new task), for comparison only.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[100, 101, 102])
    parser.add_argument("--budget", default="{}", help="Budget fields over full, as JSON")
    parser.add_argument("--no-frame", action="store_true")
    args = parser.parse_args()

    from producers.embodiment.experiments import samebody_arm
    from producers.embodiment.policies import transfer
    from producers.embodiment.tasks import family as families

    if args.no_frame:
        arm = families.family("arm")
        object.__setattr__(arm, "task_frame", families._no_frame)
        transfer.frame_width = lambda task: 0  # type: ignore[assignment]
    budget = transfer.Budget.from_dict({"n_adapt": 5, **json.loads(args.budget)})
    print(json.dumps({"budget": budget.to_dict(), "no_frame": args.no_frame}), flush=True)
    bonus = []
    for seed in args.seeds:
        same, cross = [], []
        for unit, s, _ in samebody_arm.items(samebody_arm.BODIES, [seed], {}):
            t = time.perf_counter()
            row = samebody_arm.measures(unit, s, budget)
            (same if unit["source"] == unit["target"] else cross).append(row["transfer_gain"])
            out = {**unit, "seed": s, **row, "s": round(time.perf_counter() - t, 1)}
            print(json.dumps(out), flush=True)
        bonus.append(float(np.mean(same) - np.mean(cross)))
        summary = {"seed": seed, "same": np.mean(same), "cross": np.mean(cross)}
        print(json.dumps({**summary, "bonus": bonus[-1]}), flush=True)
    print(json.dumps({"mean_bonus": float(np.mean(bonus)), "bonus": bonus}), flush=True)


if __name__ == "__main__":
    main()
