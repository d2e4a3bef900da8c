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
        [--rules obrien_fleming,pocock,open_ended]

``--rules`` (default obrien_fleming) runs each named rule on the same looks: the
Lan-DeMets rules with ``plan: {units: N}``, ``sequential: {looks: 10, spending: ...}``;
``open_ended`` with neither (look k at 6 alpha / (pi^2 k^2)). Power is a pass at any
look; ``power / fixed`` is its ratio to the fixed test's on the same datasets.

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
from gate_service.claims import ClaimData, decisions_only, evaluate_claim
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


#: the sequential rules `--rules` may name: the extra spec fields of each (the plan is
#: the whole dataset's units, filled in per trial), ``open_ended`` none at all
RULES = ("obrien_fleming", "pocock", "open_ended")


def rule_fields(rule: str, n_plan: int) -> dict[str, object]:
    if rule == "open_ended":
        return {}
    return {"plan": {"units": n_plan}, "sequential": {"looks": LOOKS, "spending": rule}}


def run_design(
    design: Design, datasets: int, rules: tuple[str, ...] = ("obrien_fleming",)
) -> dict[str, float]:
    """Rates and mean items of the fixed test and each rule, under the null and the
    planted effect (keys ``<null|alt>_<fixed|rule>`` and ``..._hits``, ``..._items``)."""
    fixed_spec = design.spec({"sequential": {"looks": 1}})
    out: dict[str, float] = {}
    for effect in (False, True):
        key = "alt" if effect else "null"
        hits = dict.fromkeys(("fixed", *rules), 0)
        items = dict.fromkeys(("fixed", *rules), 0.0)
        for trial in range(datasets):
            looks, _ = design.data(trial + (10_000 if effect else 0), effect)
            n_plan = len(looks[-1].table.units)
            hits["fixed"] += evaluate_claim(fixed_spec, looks[-1]).verdict == "pass"
            items["fixed"] += n_plan
            for rule in rules:
                evaluations = run_looks(design.spec(rule_fields(rule, n_plan)), looks)
                # a pass at any look: the sequential rules stop at their first crossing,
                # the open-ended rule at its first pass (a fail there is not final)
                hits[rule] += any(e.verdict == "pass" for e in evaluations)
                items[rule] += len(looks[len(evaluations) - 1].table.units)
        for name in hits:
            out[f"{key}_{name}"] = hits[name] / datasets
            out[f"{key}_{name}_hits"] = hits[name]
            out[f"{key}_{name}_items"] = items[name] / datasets
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--datasets", type=int, default=500)
    parser.add_argument("--designs", default="iid,cluster,crossed")
    parser.add_argument(
        "--rules",
        default="obrien_fleming",
        help=f"comma-separated, of {', '.join(RULES)}: each against the fixed test",
    )
    args = parser.parse_args()
    rules = tuple(args.rules.split(","))
    unknown = sorted(set(rules) - set(RULES))
    if unknown:
        parser.error(f"--rules: {unknown} not among {list(RULES)}")
    started = time.perf_counter()
    print(f"{args.datasets} datasets per design and hypothesis; {LOOKS} looks under each "
          "rule vs the fixed plan (one test at alpha); one-sided nominal 0.025")  # fmt: skip
    print(
        "| design | rule | false pass | power | power / fixed | items (null) "
        "| items (effect) | saving (effect) |"
    )
    print("|" + "---|" * 8)
    for name in args.designs.split(","):
        t0 = time.perf_counter()
        with decisions_only():  # the verdicts count, not their units-needed extras
            r = run_design(DESIGNS[name], args.datasets, rules)
        n = args.datasets
        for rule in ("fixed", *rules):
            low, high = clopper_pearson(int(r[f"null_{rule}_hits"]), n)
            ratio = r[f"alt_{rule}"] / r["alt_fixed"] if r["alt_fixed"] else float("nan")
            saving = 1.0 - r[f"alt_{rule}_items"] / r["alt_fixed_items"]
            print(
                f"| {name} | {rule} | {r[f'null_{rule}']:.3f} [{low:.3f}, {high:.3f}] "
                f"| {r[f'alt_{rule}']:.3f} | {ratio:.2f} | {r[f'null_{rule}_items']:.1f} "
                f"| {r[f'alt_{rule}_items']:.1f} | {saving:.0%} |",
                flush=True,
            )
        print(f"{name}: {time.perf_counter() - t0:.0f} s", flush=True)
    print(f"wall time {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
