"""The campaign, diversity and same-body experiments as planned work (no simulation):
item counts, the deterministic nested source sets, the volume arithmetic, protocols."""

from __future__ import annotations

import itertools
import json
from collections import Counter, defaultdict
from pathlib import Path

import pytest

from producers.embodiment import plans
from producers.embodiment.experiments import PAPER_BODIES, diversity, loo
from producers.embodiment.policies.transfer import FULL, Budget
from producers.embodiment.producer import (
    ARM_EXPERT,
    CAMPAIGN,
    DIVERSITY,
    SAMEBODY,
    SAMEBODY_ARM,
    EmbodimentProducer,
)
from producers.embodiment.sim.robots import ROBOT_NAMES, get_robot
from schemas import ResultRow

SAMEBODY_BODIES = ("ur5e", "ur10e", "panda")


def _items(plan: str, experiment: str) -> list[plans.PlanItem]:
    return [i for i in plans.plan_items(plans.load_plan(plan)) if i.experiment == experiment]


def test_campaign_plan_is_42_pairs_at_three_seeds() -> None:
    plan = plans.load_plan("campaign")
    assert plan.bodies == PAPER_BODIES
    assert {get_robot(b).robot_class for b in plan.bodies} == {"arm", "quadruped", "humanoid"}
    assert plan.budget == FULL
    items = _items("campaign", "campaign")
    assert len(items) == 126
    keys = [(i.unit["source"], i.unit["target"], i.seed) for i in items]
    assert keys == [
        (s, t, seed) for seed in (0, 1, 2) for s, t in itertools.permutations(PAPER_BODIES, 2)
    ]
    assert len({(s, t) for s, t, _ in keys}) == 42
    assert all(Budget.from_dict(i.params["budget"]) == FULL for i in items)
    # the other experiments are not in this plan
    assert {i.experiment for i in plans.plan_items(plan)} == {"campaign"}


def test_samebody_plan_is_nine_pairs_including_x_to_x_at_ten_seeds() -> None:
    plan = plans.load_plan("samebody")
    assert plan.bodies == SAMEBODY_BODIES
    assert plan.budget == Budget.from_dict({"n_adapt": 5}, FULL)
    items = _items("samebody", "samebody")
    assert len(items) == 90
    pairs = Counter((i.unit["source"], i.unit["target"]) for i in items)
    assert set(pairs) == set(itertools.product(SAMEBODY_BODIES, repeat=2))
    assert set(pairs.values()) == {10}
    assert sum(s == t for s, t in pairs) == 3
    assert sorted({i.seed for i in items}) == list(range(10))


def test_samebody_arm_plan_is_the_control_on_the_arm_task() -> None:
    plan = plans.load_plan("samebody-arm")
    assert plan.bodies == SAMEBODY_BODIES
    assert plan.budget == Budget.from_dict({"n_adapt": 5}, FULL)
    items = _items("samebody-arm", "samebody_arm")
    assert len(items) == 90
    pairs = Counter((i.unit["source"], i.unit["target"]) for i in items)
    assert set(pairs) == set(itertools.product(SAMEBODY_BODIES, repeat=2))
    assert set(pairs.values()) == {10}
    assert sorted({i.seed for i in items}) == list(range(10))
    assert {i.experiment for i in plans.plan_items(plan)} == {"samebody_arm"}
    producer = EmbodimentProducer()
    protocol = producer.protocol("samebody-arm")
    assert protocol[SAMEBODY_ARM]["task"] == "arm.v1"
    assert protocol[SAMEBODY_ARM]["budget"]["n_adapt"] == 5
    assert protocol[ARM_EXPERT]["task"] == "arm.v1"
    work = producer.work("samebody-arm")
    assert [w.unit["robot"] for w in work if w.experiment == ARM_EXPERT] == list(SAMEBODY_BODIES)
    assert sum(w.experiment == SAMEBODY_ARM for w in work) == 90


def test_the_arm_task_plans_arms_only() -> None:
    with pytest.raises(plans.PlanError, match="the arm task is for the fixed-base arms"):
        plans.parse_plan(
            {"bodies": ["ur5e", "go2"], "experiments": {"samebody_arm": {"seeds": [0]}}}
        )


@pytest.mark.parametrize(
    ("plan_name", "key", "task", "bodies"),
    [
        (
            "samebody-quadruped",
            "samebody_quadruped",
            "locomotion.v2",
            ("unitree_a1", "anymal_c", "spot"),
        ),
        (
            "samebody-humanoid",
            "samebody_humanoid",
            "humanoid.v1",
            ("g1", "robotis_op3", "fourier_n1"),
        ),
    ],
)
def test_class_control_plans_are_the_control_on_each_class_task(
    plan_name: str, key: str, task: str, bodies: tuple[str, ...]
) -> None:
    from producers.embodiment.experiments.samebody_class import CONTROLS

    plan = plans.load_plan(plan_name)
    assert plan.bodies == bodies
    assert plan.budget == Budget.from_dict({"n_adapt": 5}, FULL)
    items = _items(plan_name, key)
    pairs = Counter((i.unit["source"], i.unit["target"]) for i in items)
    assert set(pairs) == set(itertools.product(bodies, repeat=2))
    assert set(pairs.values()) == {10}
    assert sorted({i.seed for i in items}) == list(range(10))
    producer = EmbodimentProducer()
    name = CONTROLS[key].name
    protocol = producer.protocol(plan_name)
    assert protocol[name]["task"] == task
    assert protocol[name]["budget"]["n_adapt"] == 5
    assert name in {spec.name for spec in producer.experiments()}
    work = [w for w in producer.work(plan_name) if w.experiment == name]
    assert len(work) == 90
    with pytest.raises(plans.PlanError, match=f"experiments.{key} runs the"):
        plans.parse_plan({"bodies": [bodies[0], "ur5e"], "experiments": {key: {"seeds": [0]}}})


@pytest.mark.parametrize(
    ("plan_name", "key", "fixed", "seeds", "bodies", "task"),
    [
        ("samebody-arm-v3", "samebody_arm_v3", {"n_source": 800}, range(10), SAMEBODY_BODIES, "arm.v1"),
        (
            "samebody-arm-v4",
            "samebody_arm_v4",
            {"n_source": 800, "n_eval": 200},
            range(10, 20),
            SAMEBODY_BODIES,
            "arm.v1",
        ),
        (
            "samebody-arm-v5",
            "samebody_arm_v5",
            {"n_source": 800, "n_eval": 200, "interface": 8},
            range(20, 30),
            SAMEBODY_BODIES,
            "arm.v1",
        ),
        (
            "samebody-arm-v6",
            "samebody_arm_v6",
            {"n_source": 800, "n_eval": 200, "interface": 8, "restarts": 4},
            range(30, 40),
            SAMEBODY_BODIES,
            "arm.v1",
        ),
        (
            "samebody-quadruped-v2",
            "samebody_quadruped_v2",
            {"task_frame": 14, "encoder_width": 64},
            range(10),
            ("anymal_c", "anymal_b", "unitree_go1"),
            "locomotion.v2",
        ),
    ],
)
def test_the_later_class_controls_fix_their_budget(
    plan_name: str,
    key: str,
    fixed: dict[str, int],
    seeds: range,
    bodies: tuple[str, ...],
    task: str,
) -> None:
    from producers.embodiment.experiments.samebody_class import CONTROLS

    plan = plans.load_plan(plan_name)
    assert plan.bodies == bodies
    assert plan.budget == Budget.from_dict({"n_adapt": 5, **fixed}, FULL)
    items = _items(plan_name, key)
    pairs = Counter((i.unit["source"], i.unit["target"]) for i in items)
    assert set(pairs) == set(itertools.product(bodies, repeat=2))
    assert set(pairs.values()) == {10}
    assert sorted({i.seed for i in items}) == list(seeds)
    control = CONTROLS[key]
    protocol = EmbodimentProducer().protocol(plan_name)[control.name]
    assert protocol["task"] == task
    assert {k: protocol["policy"][k] for k in fixed} == fixed
    assert {k: protocol["budget"][k] for k in fixed} == fixed
    # a plan whose budget says otherwise is refused, naming the field
    for field in fixed:
        with pytest.raises(plans.PlanError, match=f"budget.{field}: experiments.{key} fixes"):
            plans.parse_plan(
                {
                    "bodies": list(bodies),
                    "experiments": {key: {"seeds": [0]}},
                    "budget": {"base": "full", "n_adapt": 5, **{**fixed, field: 50}},
                }
            )
    # and so is such a budget reaching the item itself
    with pytest.raises(ValueError, match=f"budget.{next(iter(fixed))}"):
        control.measures({"source": bodies[0], "target": bodies[0]}, 0, FULL)


def test_the_quadruped_v1_control_keeps_the_familys_path() -> None:
    from producers.embodiment.experiments.samebody_class import CONTROLS

    assert CONTROLS["samebody_quadruped_v2"].name == "embodiment.samebody_quadruped.v2"
    v1 = EmbodimentProducer().protocol("samebody-quadruped")[CONTROLS["samebody_quadruped"].name]
    assert "encoder_width" not in v1["budget"] and "task_frame" not in v1["budget"]


def test_dose_plan_is_each_arm_to_itself_at_three_source_sizes() -> None:
    from producers.embodiment.experiments.samebody_class import DOSE_LEVELS, DOSE_NAME

    plan = plans.load_plan("samebody-dose")
    items = _items("samebody-dose", "samebody_dose")
    cells = Counter((i.unit["target"], i.unit["n_source"]) for i in items)
    assert set(cells) == {(b, str(n)) for b in SAMEBODY_BODIES for n in DOSE_LEVELS}
    assert set(cells.values()) == {10}
    assert plan.budget == Budget.from_dict({"n_adapt": 5}, FULL)
    producer = EmbodimentProducer()
    assert producer.protocol("samebody-dose")[DOSE_NAME]["task"] == "arm.v1"
    assert sum(w.experiment == DOSE_NAME for w in producer.work("samebody-dose")) == 90
    with pytest.raises(plans.PlanError, match="the arm task is for the fixed-base arms"):
        plans.parse_plan({"bodies": ["go2"], "experiments": {"samebody_dose": {"seeds": [0]}}})


def test_diversity_plan_is_the_grid() -> None:
    plan = plans.load_plan("diversity")
    assert plan.bodies == PAPER_BODIES
    assert plan.budget == Budget.from_dict({"n_adapt": 20}, FULL)
    items = _items("diversity", "diversity")
    cells = Counter(
        (i.unit["design"], int(i.unit["k"]), int(i.unit["episodes_per_source"]), i.seed)
        for i in items
    )
    expected: set[tuple[str, int, int, int]] = set()
    for total, seeds in ((30, (0, 1)), (60, (0, 1, 2)), (120, (0, 1))):
        expected |= {("controlled", k, total // k, s) for k in (1, 3, 6) for s in seeds}
    expected |= {("uncontrolled", k, 20, s) for k in (1, 3, 6) for s in (0, 1, 2)}
    assert set(cells) == expected
    assert set(cells.values()) == {7}  # one item per held-out body
    assert len(items) == 7 * len(expected) == 210
    assert {i.unit["target"] for i in items} == set(PAPER_BODIES)
    # 60 x 1, 20 x 3, 10 x 6 at T = 60 (the paper's volume-controlled split)
    t60 = {(k, e) for d, k, e, _ in cells if d == "controlled" and k * e == 60}
    assert t60 == {(1, 60), (3, 20), (6, 10)}


def test_volume_arithmetic() -> None:
    """total_episodes = k x episodes_per_source = T on controlled rows; the uncontrolled
    rows hold 20 per source, so their total (and T) grows with k."""
    grid = plans.load_plan("diversity").diversity
    assert grid is not None
    for cell in grid.cells:
        unit = {
            "target": "ur5e",
            "design": cell.design,
            "k": str(cell.k),
            "episodes_per_source": str(cell.episodes_per_source),
        }
        t = diversity.covariates(unit)["t"]
        assert t == cell.total_episodes == cell.k * cell.episodes_per_source
        if cell.design == "controlled":
            assert t in (30, 60, 120)
        else:
            assert (cell.episodes_per_source, t) == (20, 20 * cell.k)
    totals = sorted(c.total_episodes for c in grid.cells if c.design == "uncontrolled")
    assert totals == [20, 60, 120]


def test_source_sets_are_deterministic_nested_permutations() -> None:
    items = _items("diversity", "diversity")
    by_target_seed: dict[tuple[str, int], dict[int, list[str]]] = defaultdict(dict)
    for item in items:
        chosen = item.params["sources"]
        k = int(item.unit["k"])
        assert len(chosen) == len(set(chosen)) == k
        assert item.unit["target"] not in chosen
        earlier = by_target_seed[item.unit["target"], item.seed].setdefault(k, chosen)
        assert earlier == chosen  # the same set for every design and total at this k
    for (target, seed), sets in by_target_seed.items():
        order = diversity.source_order(target, seed)
        assert sorted(order) == sorted(b for b in ROBOT_NAMES if b != target)
        assert order == diversity.source_order(target, seed)  # a pure function of the key
        assert sets[1] == sets[3][:1] and sets[3] == sets[6][:3]  # nested
        assert sets[6] == list(order[:6])
    # different (target, seed) keys draw different permutations
    orders = {diversity.source_order(t, s) for t, s in by_target_seed}
    assert len(orders) == len(by_target_seed) == 21
    # pinned: the committed data were made with exactly these sets
    assert diversity.sources("ur5e", 0, 6) == diversity.source_order("ur5e", 0)[:6]
    assert diversity.source_order("ur5e", 0)[:6] == PINNED_UR5E_SEED0


PINNED_UR5E_SEED0 = (  # data/README.md lists every set of the committed run
    "anymal_c",
    "unitree_go1",
    "fourier_n1",
    "robotstudio_so101",
    "anymal_b",
    "stanford_tidybot",
)


def test_diversity_measures_refuse_sources_off_the_rule() -> None:
    unit = {"target": "ur5e", "design": "controlled", "k": "3", "episodes_per_source": "20"}
    wrong = list(diversity.source_order("ur5e", 0)[1:4])
    with pytest.raises(ValueError, match="not the rule's first 3"):
        diversity.measures(unit, 0, FULL, {}, wrong)


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ({"controlled": {"totals": [30], "k": [4], "seeds": {"30": [0]}}}, "does not split"),
        ({"controlled": {"totals": [30], "k": [1], "seeds": {"60": [0]}}}, "one seed list"),
        ({"controlled": {"totals": [30], "k": [1]}}, r"missing \['seeds'\]"),
        ({"uncontrolled": {"episodes_per_source": 0, "k": [1], "seeds": [0]}}, "positive int"),
        ({"uncontrolled": {"episodes_per_source": 2, "k": [29], "seeds": [0]}}, "k = 29"),
        ({"designs": {}}, "'controlled' and/or 'uncontrolled'"),
    ],
)
def test_bad_diversity_sections_name_the_field(section: dict, message: str) -> None:
    with pytest.raises(plans.PlanError, match=message):
        plans.parse_plan({"bodies": ["ur5e"], "experiments": {"diversity": section}})


def test_protocols_and_specs() -> None:
    producer = EmbodimentProducer()
    names = {s.name for s in producer.experiments()}
    assert {CAMPAIGN, DIVERSITY, SAMEBODY} <= names
    spec = {s.name: s for s in producer.experiments()}
    assert list(spec[DIVERSITY].unit_keys) == ["target", "design", "k", "episodes_per_source"]
    assert spec[DIVERSITY].measures["total_episodes"].type == "count"
    assert spec[SAMEBODY].covariates["same_body"] == "bool"
    assert spec[CAMPAIGN].measures == spec["embodiment.pairwise.v1"].measures
    full = producer.protocol("diversity")[DIVERSITY]
    assert full["budget"]["n_adapt"] == 20 and full["sources"] == diversity.SOURCE_RULE
    assert full["pool"] == list(ROBOT_NAMES)
    assert producer.protocol("paper-smoke")[DIVERSITY] != full
    assert producer.protocol("samebody")[SAMEBODY]["budget"]["n_adapt"] == 5
    assert producer.protocol("campaign")[CAMPAIGN]["budget"] == FULL.to_dict()
    assert set(producer.protocol("campaign")) == {"embodiment.expert.v1", CAMPAIGN}
    # every planned item is JSON and names its producer experiment
    for plan in ("campaign", "samebody", "diversity"):
        work = producer.work(plan)
        assert {w.experiment for w in work} <= names
        for w in work:
            assert json.loads(json.dumps(w.params)) == w.params


def test_rows_validate_against_the_specs() -> None:
    """A row shaped as the producer shapes it is accepted by the schema (no simulation)."""
    producer = EmbodimentProducer()
    spec = {s.name: s for s in producer.experiments()}[DIVERSITY]
    unit = {"target": "go2", "design": "uncontrolled", "k": "6", "episodes_per_source": "20"}
    row = ResultRow(
        unit=unit,
        replicate=0,
        measures={
            "success_fewshot": 0.5,
            "success_scratch": 0.4,
            "transfer_gain": 0.1,
            "n_eval": 50,
            "total_episodes": 120,
        },
        covariates=diversity.covariates(unit),
    )
    assert set(row.measures) == set(spec.measures)
    assert set(row.covariates) == set(spec.covariates)
    assert row.covariates == {"target_class": "quadruped", "t": 120.0}


def test_phase_log_sums_each_workers_last_line(tmp_path: Path) -> None:
    log = tmp_path / "phases.jsonl"
    lines = [
        {"pid": 1, "experiment": CAMPAIGN, "seconds": 2.0, "phases": {"source": 1.0}},
        {"pid": 2, "experiment": CAMPAIGN, "seconds": 3.0, "phases": {"source": 2.5}},
        {"pid": 1, "experiment": SAMEBODY, "seconds": 4.0, "phases": {"source": 1.5, "demos": 1}},
    ]
    log.write_text("".join(json.dumps(line) + "\n" for line in lines))
    summary = plans.summarise_phase_log(log)
    assert summary["workers"] == 2
    assert summary["phases_s"] == {"demos": 1.0, "source": 4.0}  # 1.5 (pid 1) + 2.5 (pid 2)
    assert summary["items"][CAMPAIGN] == {"n": 2, "sum_s": 5.0, "max_s": 3.0}


@pytest.mark.parametrize("count", [0, -3, 2.5, True])
def test_loo_item_refuses_a_bad_demonstration_count(count: object) -> None:
    with pytest.raises(ValueError, match="demos_per_source: must be a positive integer"):
        loo.loo_item("ur5e", 0, FULL, {}, sources=["panda"], demos_per_source=count)  # type: ignore[arg-type]
