"""Sequential claims against the fixed plan: false passes, power and items run (issue 27).

For each design, `--datasets` simulated datasets under the null and as many under a
planted effect, from the synthetic producer's own generators
(`producers.synthetic.models`), each run two ways on the same rows:

- fixed: the whole plan, one test at alpha (``sequential: {looks: 1}``);
- sequential: ``plan: {units: N}``, ``sequential: {looks: 10, spending:
  obrien_fleming}``, a look after each tenth of the plan, stopping at the first
  final look (what ``gate produce --until-decided`` does).

Designs:
- iid: the same-body contrast (gain_same - gain_cross per seed, 40 seeds, direction
  greater; planted same_effect 0.014, about 80% power for the fixed test);
- cluster: association of success_transfer with distance over the 56 ordered pairs of
  8 bodies, direction negative, cluster bootstrap by target (planted slope -0.25);
- crossed: the same, crossed bootstrap over source and target.

Every look is the service's own (`gate_service.verdicts.sequential.evaluate_look` via
`calibration.sequential.run_looks`), in-process. Printed: the false-pass
rate (with its exact 95% interval), power, and the mean items run under each rule,
and the saving of the sequential rule as a ratio of the fixed plan's items.

    python -m benchmarks.sequential [--datasets 500] [--designs iid,cluster,crossed]

(as a module from the repository root: run as a file, ``benchmarks/calibration.py``
would shadow the ``calibration`` package it imports)
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from calibration import clopper_pearson
from calibration.data import Row, claim_data, claim_spec
from calibration.sequential import run_looks
from gate_service.claims import ClaimData, evaluate_claim
from producers.synthetic import EXPERIMENTS, PAIRWISE, SAMEBODY
from producers.synthetic.models import (
    PairwiseConfig,
    SameBodyConfig,
    pairwise_row,
    pairwise_world,
    samebody_row,
)
from schemas import ClaimSpec

SPECS = {spec.name: spec for spec in EXPERIMENTS}
LOOKS = 10
N_BOOT = 1000
SEEDS = 40
BODIES = 8


@dataclass(frozen=True)
class Design:
    name: str
    spec: Callable[[dict[str, object]], ClaimSpec]
    data: Callable[[int, bool], tuple[list[ClaimData], int]]  # looks, items per look


def _iid_spec(extra: dict[str, object]) -> ClaimSpec:
    return claim_spec(
        name="bench-iid",
        kind="contrast",
        experiment=SAMEBODY,
        measures=["gain_same", "gain_cross"],
        direction="greater",
        n_boot=N_BOOT,
        **extra,
    )


def _iid_data(trial: int, effect: bool) -> tuple[list[ClaimData], int]:
    config = SameBodyConfig(seeds=SEEDS, same_effect=0.014 if effect else 0.0, cross_mean=0.05,
                            dataset_seed=trial)  # fmt: skip
    rows: list[Row] = []
    for seed in range(SEEDS):
        values = samebody_row(config, seed)
        rows.append(({"seed": str(seed)}, None, values["measures"], values["covariates"]))  # type: ignore[arg-type]
    step = SEEDS // LOOKS
    return [claim_data(SPECS[SAMEBODY], rows[: step * (k + 1)]) for k in range(LOOKS)], step


def _pair_spec(scheme: str) -> Callable[[dict[str, object]], ClaimSpec]:
    keys = ["target"] if scheme == "cluster" else ["source", "target"]

    def spec(extra: dict[str, object]) -> ClaimSpec:
        return claim_spec(
            name=f"bench-{scheme}",
            kind="association",
            experiment=PAIRWISE,
            outcome="success_transfer",
            x={"covariate": "distance"},
            direction="negative",
            n_boot=N_BOOT,
            bootstrap={"scheme": scheme, "keys": keys},
            # the pairs' design is shared; the benchmark measures these two rules on them
            scheme_exception=f"the benchmark measures the {scheme} rule on the pairs",
            **extra,
        )

    return spec


def _pair_data(trial: int, effect: bool) -> tuple[list[ClaimData], int]:
    config = PairwiseConfig(n_bodies=BODIES, seeds=1, n_eval=50,
                            distance_slope=-0.25 if effect else 0.0, dataset_seed=trial)  # fmt: skip
    world = pairwise_world(config)
    pairs = [(s, t) for s in world.bodies for t in world.bodies if s != t]
    order = np.random.default_rng([trial, 7]).permutation(len(pairs))
    rows: list[Row] = []
    for index in order:
        source, target = pairs[int(index)]
        values = pairwise_row(config, source, target, 0)
        rows.append(({"source": source, "target": target}, 0, values["measures"], values["covariates"]))  # type: ignore[arg-type]  # fmt: skip
    n = len(rows)
    cuts = [round(n * (k + 1) / LOOKS) for k in range(LOOKS)]
    return [claim_data(SPECS[PAIRWISE], rows[:c]) for c in cuts], n // LOOKS


DESIGNS = {
    "iid": Design("iid", _iid_spec, _iid_data),
    "cluster": Design("cluster", _pair_spec("cluster"), _pair_data),
    "crossed": Design("crossed", _pair_spec("crossed"), _pair_data),
}


def run_design(design: Design, datasets: int) -> dict[str, float]:
    """Rates and mean items of both rules under the null and the planted effect."""
    fixed_spec = design.spec({"sequential": {"looks": 1}})
    out: dict[str, float] = {}
    for effect in (False, True):
        fixed_pass = seq_pass = 0
        seq_items = 0.0
        full_items = 0.0
        for trial in range(datasets):
            looks, _ = design.data(trial + (10_000 if effect else 0), effect)
            n_plan = len(looks[-1].table.units)
            seq_spec = design.spec(
                {"plan": {"units": n_plan},
                 "sequential": {"looks": LOOKS, "spending": "obrien_fleming"}}
            )  # fmt: skip
            fixed_pass += evaluate_claim(fixed_spec, looks[-1]).verdict == "pass"
            evaluations = run_looks(seq_spec, looks)
            seq_pass += evaluations[-1].verdict == "pass"
            seq_items += len(looks[len(evaluations) - 1].table.units)
            full_items += n_plan
        key = "alt" if effect else "null"
        out[f"{key}_fixed"] = fixed_pass / datasets
        out[f"{key}_seq"] = seq_pass / datasets
        out[f"{key}_fixed_hits"] = fixed_pass
        out[f"{key}_seq_hits"] = seq_pass
        out[f"{key}_items_fixed"] = full_items / datasets
        out[f"{key}_items_seq"] = seq_items / datasets
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--datasets", type=int, default=500)
    parser.add_argument("--designs", default="iid,cluster,crossed")
    args = parser.parse_args()
    started = time.perf_counter()
    print(f"{args.datasets} datasets per design and hypothesis; 10 looks (O'Brien-Fleming) "
          "vs the fixed plan (one test at alpha); one-sided nominal 0.025")  # fmt: skip
    header = (
        "| design | false pass fixed | false pass 10 looks | power fixed | power 10 looks "
        "| items fixed | items 10 looks (null) | items 10 looks (effect) | saving (effect) |"
    )
    print(header)
    print("|" + "---|" * 9)
    for name in args.designs.split(","):
        t0 = time.perf_counter()
        r = run_design(DESIGNS[name], args.datasets)
        n = args.datasets
        lo_f, hi_f = clopper_pearson(int(r["null_fixed_hits"]), n)
        lo_s, hi_s = clopper_pearson(int(r["null_seq_hits"]), n)
        saving = 1.0 - r["alt_items_seq"] / r["alt_items_fixed"]
        print(
            f"| {name} | {r['null_fixed']:.3f} [{lo_f:.3f}, {hi_f:.3f}] "
            f"| {r['null_seq']:.3f} [{lo_s:.3f}, {hi_s:.3f}] | {r['alt_fixed']:.3f} "
            f"| {r['alt_seq']:.3f} | {r['alt_items_fixed']:.1f} | {r['null_items_seq']:.1f} "
            f"| {r['alt_items_seq']:.1f} | {saving:.0%} ({time.perf_counter() - t0:.0f} s) |",
            flush=True,
        )
    print(f"wall time {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
