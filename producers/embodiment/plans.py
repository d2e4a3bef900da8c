"""Plans as data: which bodies, which seeds, which experiments, which budget.

A plan is a JSON file, either registered (``plans/<name>.json`` beside this
module: ``smoke``, ``full``) or given by path::

    {
      "name": "smoke",
      "description": "...",
      "bodies": ["robotstudio_so101", ...] | "all",
      "experiments": {"pairwise": {"seeds": [0]}, "loo": {"seeds": [0]},
                      "campaign": {"seeds": [0, 1, 2]}, "samebody": {"seeds": [0, ...]},
                      "diversity": {"controlled": {...}, "uncontrolled": {...}},
                      "locomotion": {"seeds": [0, 1, 2]}, "graphpolicy": {"seeds": [0, 1, 2]},
                      "samebody_arm": {"seeds": [0, ...]}},
      "budget": "smoke" | {"base": "smoke", "n_eval": 20, ...}
    }

``plan_items`` lists the work: one ``pairwise`` item per ordered pair of
distinct bodies and seed, one ``loo`` item per body and seed (its sources: the
plan's other bodies); ``campaign`` as ``pairwise`` (paper §4.1), ``samebody`` every
ordered pair including X -> X (§4.6), ``diversity`` one item per target body, seed and
grid cell (§4.4; the section's format in ``experiments/diversity.py``), ``locomotion`` as
``pairwise`` on the locomotion task (§4.5; its bodies must be quadrupeds the task is
defined for, ``experiments.locomotion.BODIES``), ``graphpolicy`` one item per held-out arm
and seed, its training arms the plan's other bodies (§4.7; its bodies must be fixed-base
arms, ``experiments.graphpolicy.ARMS``), ``samebody_arm`` as ``samebody`` on the arm task
(``experiments.samebody_arm``; its bodies must be arms), ``samebody_quadruped`` and
``samebody_humanoid`` as ``samebody`` on those classes' tasks
(``experiments.samebody_class``), ``samebody_dose`` each arm X -> X with the source
pretrained at three levels of demonstrations. Each item's
``params`` is JSON and carries everything ``run_item`` needs besides the morphology
features. The registered plans ``campaign``, ``diversity`` and ``samebody`` each hold
one of the three at the paper's size; ``paper-smoke`` all three at a tiny budget (tests).

``python -m producers.embodiment.plans smoke`` lists a plan's items;
``--run`` runs them here, in order, and prints per-phase timings;
``--phase-log FILE`` sums the per-phase seconds a ``gate produce`` run's workers wrote to
``$EMBODIMENT_PHASE_LOG`` (``producer.PHASE_LOG_ENV``) over those workers.
"""

from __future__ import annotations

import argparse
import itertools
import json
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from producers.embodiment.experiments import (
    campaign,
    diversity,
    graphpolicy,
    locomotion,
    loo,
    pairwise,
    samebody,
    samebody_arm,
    samebody_class,
)
from producers.embodiment.experiments.diversity import Grid as DiversityGrid
from producers.embodiment.experiments.samebody_class import CONTROLS, DOSE_KEY
from producers.embodiment.policies import transfer
from producers.embodiment.policies.transfer import BUDGETS, Budget
from producers.embodiment.sim.robots import ROBOT_NAMES, get_robot

PLANS_DIR = Path(__file__).resolve().parent / "plans"
EXPERIMENTS: tuple[str, ...] = (
    "pairwise",
    "loo",
    "campaign",
    "samebody",
    "diversity",
    "locomotion",
    "graphpolicy",
    "samebody_arm",
    *CONTROLS,
    DOSE_KEY,
)
_NEEDS_FEATURES = ("loo", "diversity")
_PLAN_FIELDS = {"name", "description", "bodies", "experiments", "budget"}


class PlanError(ValueError):
    """A plan that cannot be read: unknown name, bad field, unknown body."""


@dataclass(frozen=True)
class Plan:
    name: str
    bodies: tuple[str, ...]
    pairwise_seeds: tuple[int, ...]
    loo_seeds: tuple[int, ...]
    budget: Budget
    description: str = ""
    campaign_seeds: tuple[int, ...] = ()
    samebody_seeds: tuple[int, ...] = ()
    diversity: DiversityGrid | None = None
    locomotion_seeds: tuple[int, ...] = ()
    graphpolicy_seeds: tuple[int, ...] = ()
    samebody_arm_seeds: tuple[int, ...] = ()
    # the class controls' seeds by plan key (``samebody_class.CONTROLS``)
    control_seeds: Mapping[str, tuple[int, ...]] = field(default_factory=dict)
    dose_seeds: tuple[int, ...] = ()  # the arm control's dose-response check


@dataclass(frozen=True)
class PlanItem:
    """One unit of work: ``unit`` names the bodies, ``seed`` is the replicate."""

    experiment: str  # one of EXPERIMENTS
    unit: dict[str, str]  # {"source", "target"} | {"target"} | diversity's four keys
    seed: int
    params: dict[str, Any] = field(default_factory=dict)  # JSON: budget (+ LOO sources)


def plan_names() -> tuple[str, ...]:
    """The registered plans."""
    return tuple(sorted(p.stem for p in PLANS_DIR.glob("*.json")))


def load_plan(name_or_path: str | Path) -> Plan:
    """A registered plan by name, or a plan JSON file by path."""
    path = PLANS_DIR / f"{name_or_path}.json"
    if not path.is_file():
        path = Path(name_or_path)
    if not path.is_file():
        raise PlanError(f"plan {str(name_or_path)!r}: not one of {plan_names()} nor a file")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise PlanError(f"plan {str(path)!r}: not JSON ({error})") from None
    return parse_plan(data, default_name=path.stem)


def parse_plan(data: Mapping[str, Any], *, default_name: str = "plan") -> Plan:
    """A ``Plan`` from its JSON object (see the module docstring)."""
    if not isinstance(data, Mapping):
        raise PlanError("plan: expected a JSON object")
    unknown = sorted(set(data) - _PLAN_FIELDS)
    if unknown:
        raise PlanError(f"plan: unknown fields {unknown}; fields are {sorted(_PLAN_FIELDS)}")
    experiments = data.get("experiments", {})
    if not isinstance(experiments, Mapping) or not set(experiments) <= set(EXPERIMENTS):
        raise PlanError(f"experiments: expected an object with keys among {EXPERIMENTS}")
    bodies = _bodies(data.get("bodies", "all"))
    seeds = {name: _seeds(name, spec) for name, spec in experiments.items() if name != "diversity"}
    paired = ("pairwise", "loo", "campaign", "locomotion", "graphpolicy")
    if any(seeds.get(n) for n in paired) and len(bodies) < 2:
        raise PlanError(f"bodies: pairs and leave-one-out need at least 2 bodies, got {bodies}")
    if seeds.get("locomotion") and not set(bodies) <= set(locomotion.BODIES):
        others = sorted(set(bodies) - set(locomotion.BODIES))
        raise PlanError(
            f"bodies: the locomotion task is defined for {list(locomotion.BODIES)} only, "
            f"not {others}"
        )
    if seeds.get("graphpolicy") and not set(bodies) <= set(graphpolicy.ARMS):
        others = sorted(set(bodies) - set(graphpolicy.ARMS))
        raise PlanError(
            f"bodies: the graph policy experiment is over the fixed-base arms "
            f"{list(graphpolicy.ARMS)} only, not {others}"
        )
    if seeds.get("samebody_arm") or seeds.get(DOSE_KEY):
        from producers.embodiment.tasks.arm.task import ARMS

        if not set(bodies) <= set(ARMS):
            others = sorted(set(bodies) - set(ARMS))
            raise PlanError(f"bodies: the arm task is for the fixed-base arms only, not {others}")
    budget = _budget(data.get("budget", "full"))
    unrestarted = sorted(k for k in ("loo", "diversity", "graphpolicy") if k in experiments)
    if budget.restarts != 1 and unrestarted:
        raise PlanError(
            f"budget.restarts: {budget.restarts} restarts are for the experiments of pairwise "
            f"rows; experiments {unrestarted} adapt once per item"
        )
    for name in ("task_frame", "encoder_width"):
        if getattr(budget, name) and unrestarted:
            raise PlanError(
                f"budget.{name}: the policy variant is for the experiments of pairwise rows; "
                f"experiments {unrestarted} build their own networks"
            )
    for key, control in CONTROLS.items():
        if seeds.get(key) and not set(bodies) <= set(control.allowed):
            others = sorted(set(bodies) - set(control.allowed))
            raise PlanError(
                f"bodies: experiments.{key} runs the {control.task} task, defined for "
                f"{list(control.allowed)} only, not {others}"
            )
        if seeds.get(key):
            try:
                control.check_budget(budget)
            except ValueError as error:
                raise PlanError(str(error)) from None
    grid = None
    if "diversity" in experiments:
        try:
            grid = diversity.parse_grid(experiments["diversity"])
        except ValueError as error:
            raise PlanError(str(error)) from None
    return Plan(
        name=str(data.get("name", default_name)),
        bodies=bodies,
        pairwise_seeds=seeds.get("pairwise", ()),
        loo_seeds=seeds.get("loo", ()),
        budget=budget,
        description=str(data.get("description", "")),
        campaign_seeds=seeds.get("campaign", ()),
        samebody_seeds=seeds.get("samebody", ()),
        diversity=grid,
        locomotion_seeds=seeds.get("locomotion", ()),
        graphpolicy_seeds=seeds.get("graphpolicy", ()),
        samebody_arm_seeds=seeds.get("samebody_arm", ()),
        control_seeds={key: seeds[key] for key in CONTROLS if seeds.get(key)},
        dose_seeds=seeds.get(DOSE_KEY, ()),
    )


def _bodies(value: Any) -> tuple[str, ...]:
    if value == "all":
        return ROBOT_NAMES
    if not isinstance(value, list) or not value or not all(isinstance(b, str) for b in value):
        raise PlanError(f'bodies: expected "all" or a list of robot names, got {value!r}')
    try:
        names = tuple(get_robot(b).name for b in value)
    except KeyError as error:
        raise PlanError(f"bodies: {error.args[0]}") from None
    if len(set(names)) != len(names):
        raise PlanError(f"bodies: listed twice: {sorted({b for b in names if names.count(b) > 1})}")
    return names


def _seeds(experiment: str, spec: Any) -> tuple[int, ...]:
    seeds = spec.get("seeds") if isinstance(spec, Mapping) else None
    if set(spec or {}) - {"seeds"} or not isinstance(seeds, list) or not seeds:
        raise PlanError(f'experiments.{experiment}: expected {{"seeds": [non-negative ints]}}')
    if not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds):
        raise PlanError(f"experiments.{experiment}.seeds: expected non-negative ints, got {seeds}")
    if len(set(seeds)) != len(seeds):
        raise PlanError(f"experiments.{experiment}.seeds: listed twice in {seeds}")
    return tuple(seeds)


def _budget(value: Any) -> Budget:
    if isinstance(value, str):
        if value not in BUDGETS:
            raise PlanError(f"budget: {value!r} is not one of {sorted(BUDGETS)}")
        return BUDGETS[value]
    if not isinstance(value, Mapping):
        raise PlanError(f"budget: expected a name or an object, got {value!r}")
    overrides = dict(value)
    base = overrides.pop("base", "full")
    if base not in BUDGETS:
        raise PlanError(f"budget.base: {base!r} is not one of {sorted(BUDGETS)}")
    try:
        return Budget.from_dict(overrides, BUDGETS[base])
    except (TypeError, ValueError) as error:
        raise PlanError(f"budget: {error}") from None


def plan_items(plan: Plan) -> list[PlanItem]:
    """The plan's work, pairwise first (by seed, source, target), then leave-one-out, then
    campaign, same-body, diversity, locomotion and the graph policy (each in its module's
    order).

    Consecutive pairwise items share a source, so a worker handed a run of them
    trains that source once (``transfer.train_source`` is cached per process).
    """
    budget = plan.budget.to_dict()
    items = [
        PlanItem("pairwise", {"source": s, "target": t}, seed, {"budget": budget})
        for seed in plan.pairwise_seeds
        for s, t in itertools.permutations(plan.bodies, 2)
    ]
    items += [
        PlanItem(
            "loo",
            {"target": t},
            seed,
            {"budget": budget, "sources": [b for b in plan.bodies if b != t]},
        )
        for seed in plan.loo_seeds
        for t in plan.bodies
    ]
    triples = [("campaign", t) for t in campaign.items(plan.bodies, plan.campaign_seeds, budget)]
    triples += [("samebody", t) for t in samebody.items(plan.bodies, plan.samebody_seeds, budget)]
    if plan.diversity is not None:
        triples += [("diversity", t) for t in diversity.items(plan.bodies, plan.diversity, budget)]
    loco = locomotion.items(plan.bodies, plan.locomotion_seeds, budget)
    triples += [("locomotion", t) for t in loco]
    if plan.graphpolicy_seeds:
        graph = graphpolicy.items(plan.bodies, plan.graphpolicy_seeds, budget)
        triples += [("graphpolicy", t) for t in graph]
    arm_pairs = samebody_arm.items(plan.bodies, plan.samebody_arm_seeds, budget)
    triples += [("samebody_arm", t) for t in arm_pairs]
    for key, control_seeds in plan.control_seeds.items():
        triples += [(key, t) for t in CONTROLS[key].items(plan.bodies, control_seeds, budget)]
    dose = samebody_class.dose_items(plan.bodies, plan.dose_seeds, budget)
    triples += [(DOSE_KEY, t) for t in dose]
    items += [PlanItem(name, unit, seed, params) for name, (unit, seed, params) in triples]
    return items


def run_item(item: PlanItem, features: Mapping[str, Any] | None = None) -> dict[str, float | int]:
    """The measures of one item; ``features`` (robot -> normalised 13-vector) for ``loo``
    and ``diversity``."""
    budget = Budget.from_dict(item.params.get("budget", {}))
    if item.experiment == "pairwise":
        return pairwise.pairwise_item(item.unit["source"], item.unit["target"], item.seed, budget)
    if item.experiment == "loo":
        if features is None:
            raise ValueError("features: a loo item needs the morphology features")
        return loo.loo_item(
            item.unit["target"], item.seed, budget, features, sources=item.params.get("sources")
        )
    if item.experiment == "campaign":
        return campaign.measures(item.unit, item.seed, budget)
    if item.experiment == "samebody":
        return samebody.measures(item.unit, item.seed, budget)
    if item.experiment == "locomotion":
        return locomotion.measures(item.unit, item.seed, budget)
    if item.experiment == "samebody_arm":
        return samebody_arm.measures(item.unit, item.seed, budget)
    if item.experiment in CONTROLS:
        return CONTROLS[item.experiment].measures(item.unit, item.seed, budget)
    if item.experiment == DOSE_KEY:
        return samebody_class.dose_measures(item.unit, item.seed, budget)
    if item.experiment == "graphpolicy":
        return graphpolicy.measures(item.unit, item.seed, budget, item.params["sources"])
    if item.experiment == "diversity":
        if features is None:
            raise ValueError("features: a diversity item needs the morphology features")
        return diversity.measures(item.unit, item.seed, budget, features, item.params["sources"])
    raise ValueError(f"experiment: {item.experiment!r} is not one of {EXPERIMENTS}")


def suite_features() -> dict[str, Any]:
    """Robot -> z-scored 13-vector over the 29 bodies, from ``sim/features.py``."""
    from producers.embodiment.sim import features

    table = features.feature_table(ROBOT_NAMES)
    z = features.fit_normalisation(table).apply(table)
    return dict(zip(ROBOT_NAMES, z, strict=True))


def summarise_phase_log(path: Path) -> dict[str, Any]:
    """Per-phase seconds summed over a run's workers (each line holds its process's
    cumulative phases, so a worker's last line counts), and item seconds per experiment."""
    last: dict[int, dict[str, float]] = {}
    per_experiment: dict[str, list[float]] = {}
    for text in path.read_text().splitlines():
        line = json.loads(text)
        last[line["pid"]] = line["phases"]
        per_experiment.setdefault(line["experiment"], []).append(line["seconds"])
    phases: dict[str, float] = {}
    for worker in last.values():
        for name, seconds in worker.items():
            phases[name] = phases.get(name, 0.0) + seconds
    return {
        "workers": len(last),
        "phases_s": {k: round(v, 1) for k, v in sorted(phases.items())},
        "items": {
            name: {"n": len(times), "sum_s": round(sum(times), 1), "max_s": round(max(times), 1)}
            for name, times in sorted(per_experiment.items())
        },
    }


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("plan", help=f"a plan name {plan_names()} or a JSON file")
    parser.add_argument("--run", action="store_true", help="run the items here, in order")
    parser.add_argument("--limit", type=int, default=None, help="run only the first N items")
    parser.add_argument("--experiment", choices=EXPERIMENTS, default=None)
    parser.add_argument("--phase-log", type=Path, default=None, help="sum a run's phase log")
    args = parser.parse_args(argv)
    plan = load_plan(args.plan)
    if args.phase_log is not None:
        print(json.dumps({"plan": plan.name, **summarise_phase_log(args.phase_log)}, indent=1))
        return
    items = [i for i in plan_items(plan) if args.experiment in (None, i.experiment)]
    items = items[: args.limit]
    if not args.run:
        for item in items:
            print(json.dumps({"experiment": item.experiment, "unit": item.unit, "seed": item.seed}))
        print(f"# {len(items)} items", flush=True)
        return
    feats = suite_features() if any(i.experiment in _NEEDS_FEATURES for i in items) else None
    start = time.perf_counter()
    for item in items:
        t = time.perf_counter()
        out = run_item(item, feats)
        row = {"experiment": item.experiment, **item.unit, "seed": item.seed, **out}
        print(json.dumps({**row, "seconds": round(time.perf_counter() - t, 2)}), flush=True)
    total = time.perf_counter() - start
    phases = {k: round(v, 1) for k, v in transfer.phase_times().items()}
    print(f"# {len(items)} items in {total:.1f} s; phases (s): {json.dumps(phases)}")


if __name__ == "__main__":
    main()
