"""Plans as data: the registered plans list exactly the expected work."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import pytest

from producers.embodiment import plans
from producers.embodiment.policies.transfer import FULL, SMOKE, Budget
from producers.embodiment.sim.robots import ROBOT_NAMES, get_robot

SMOKE_BODIES = ("robotstudio_so101", "ufactory_lite6", "spot", "unitree_h1")


def test_registered_plans() -> None:
    assert plans.plan_names() == (
        "campaign",
        "diversity",
        "full",
        "graphpolicy",
        "graphpolicy-smoke",
        "locomotion",
        "locomotion-smoke",
        "paper-smoke",
        "samebody",
        "samebody-arm",
        "samebody-arm-v3",
        "samebody-arm-v4",
        "samebody-arm-v5",
        "samebody-arm-v6",
        "samebody-dose",
        "samebody-humanoid",
        "samebody-quadruped",
        "samebody-quadruped-v2",
        "smoke",
    )


def test_smoke_plan_lists_exactly_the_expected_items() -> None:
    plan = plans.load_plan("smoke")
    assert plan.bodies == SMOKE_BODIES
    assert {get_robot(b).robot_class for b in plan.bodies} == {"arm", "quadruped", "humanoid"}
    assert plan.budget == SMOKE
    items = plans.plan_items(plan)
    pairwise = [
        (i.unit["source"], i.unit["target"], i.seed) for i in items if i.experiment == "pairwise"
    ]
    assert pairwise == [(s, t, 0) for s, t in itertools.permutations(SMOKE_BODIES, 2)]
    loo = [(i.unit, i.seed, i.params["sources"]) for i in items if i.experiment == "loo"]
    assert loo == [({"target": t}, 0, [b for b in SMOKE_BODIES if b != t]) for t in SMOKE_BODIES]
    assert len(items) == 12 + 4
    for item in items:
        assert Budget.from_dict(item.params["budget"]) == SMOKE
        assert json.loads(json.dumps(item.params)) == item.params


def test_full_plan_is_the_paper_suite() -> None:
    plan = plans.load_plan("full")
    assert plan.bodies == ROBOT_NAMES and len(plan.bodies) == 29
    assert plan.budget == FULL
    assert (FULL.n_adapt, FULL.n_eval) == (30, 50)
    items = plans.plan_items(plan)
    pairs = {(i.unit["source"], i.unit["target"]) for i in items if i.experiment == "pairwise"}
    assert len(pairs) == 812 and all(s != t for s, t in pairs)
    assert {i.seed for i in items if i.experiment == "pairwise"} == {0}
    loo = [(i.unit["target"], i.seed) for i in items if i.experiment == "loo"]
    assert sorted(loo) == sorted(itertools.product(ROBOT_NAMES, (0, 1, 2)))
    assert all(len(i.params["sources"]) == 28 for i in items if i.experiment == "loo")


def test_a_plan_file_with_a_budget_override(tmp_path: Path) -> None:
    path = tmp_path / "mine.json"
    path.write_text(
        json.dumps(
            {
                "bodies": ["panda", "go2"],
                "experiments": {"pairwise": {"seeds": [3, 4]}},
                "budget": {"base": "smoke", "n_eval": 7},
            }
        )
    )
    plan = plans.load_plan(path)
    assert plan.name == "mine" and plan.loo_seeds == ()
    assert plan.budget.n_eval == 7 and plan.budget.n_adapt == SMOKE.n_adapt
    items = plans.plan_items(plan)
    assert [(i.unit["source"], i.seed) for i in items] == [
        ("panda", 3),
        ("go2", 3),
        ("panda", 4),
        ("go2", 4),
    ]


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"bodys": "all"}, "plan: unknown fields \\['bodys'\\]"),
        ({"bodies": ["panda", "nao"]}, "bodies: robot: 'nao' is not one of"),
        ({"bodies": ["panda", "panda"]}, "bodies: listed twice"),
        ({"bodies": ["panda"], "experiments": {"loo": {"seeds": [0]}}}, "at least 2 bodies"),
        ({"experiments": {"swimming": {"seeds": [0]}}}, "experiments: expected an object"),
        (
            {"bodies": ["go2", "panda"], "experiments": {"locomotion": {"seeds": [0]}}},
            "bodies: the locomotion task is defined for .* not \\['panda'\\]",
        ),
        (
            {"bodies": ["panda", "go2"], "experiments": {"graphpolicy": {"seeds": [0]}}},
            "bodies: the graph policy experiment is over the fixed-base arms .* not \\['go2'\\]",
        ),
        ({"experiments": {"diversity": {"seeds": [0]}}}, "experiments.diversity: expected"),
        ({"experiments": {"pairwise": {"seeds": [-1]}}}, "seeds: expected non-negative ints"),
        ({"budget": "huge"}, "budget: 'huge' is not one of"),
        ({"budget": {"n_evals": 3}}, "budget: budget: unknown fields \\['n_evals'\\]"),
        ({"budget": {"n_eval": 0}}, "budget: n_eval: must be positive"),
    ],
)
def test_bad_plans_name_the_field(data: dict, message: str) -> None:
    with pytest.raises(plans.PlanError, match=message):
        plans.parse_plan(data)


def test_unknown_plan_name() -> None:
    with pytest.raises(plans.PlanError, match="plan 'nope': not one of"):
        plans.load_plan("nope")


def test_the_locomotion_plan_is_the_twelve_ordered_quadruped_pairs_at_three_seeds() -> None:
    plan = plans.load_plan("locomotion")
    assert plan.budget == plans.BUDGETS["full"]
    items = plans.plan_items(plan)
    assert {i.experiment for i in items} == {"locomotion"}
    pairs = {(i.unit["source"], i.unit["target"], i.seed) for i in items}
    assert len(items) == len(pairs) == 36
    bodies = {"go2", "unitree_a1", "unitree_go1", "anymal_c"}
    assert {s for s, _, _ in pairs} == {t for _, t, _ in pairs} == bodies
    assert all(s != t for s, t, _ in pairs)
    assert {seed for _, _, seed in pairs} == {0, 1, 2}
    # by seed, then source: consecutive items share a source (cached training)
    assert [i.seed for i in items] == sorted(i.seed for i in items)


def test_the_graphpolicy_plan_holds_each_of_the_13_fixed_base_arms_out_at_three_seeds() -> None:
    plan = plans.load_plan("graphpolicy")
    items = plans.plan_items(plan)
    assert {i.experiment for i in items} == {"graphpolicy"}
    arms = {get_robot(b).name for b in ROBOT_NAMES if get_robot(b).robot_class == "arm"}
    assert set(plan.bodies) == arms - {"stanford_tidybot"}
    assert len(items) == 39 and len({(i.unit["heldout"], i.seed) for i in items}) == 39
    for item in items:
        assert sorted(item.params["sources"]) == sorted(set(plan.bodies) - {item.unit["heldout"]})


def test_restarts_are_refused_for_experiments_that_adapt_once_per_item() -> None:
    restarted = {"base": "full", "restarts": 4}
    plan = plans.parse_plan(
        {
            "bodies": ["ur5e", "panda"],
            "experiments": {"campaign": {"seeds": [0]}},
            "budget": restarted,
        }
    )
    assert plan.budget.restarts == 4
    for key in ("loo", "graphpolicy"):
        with pytest.raises(plans.PlanError, match=rf"budget.restarts: 4 restarts .*\['{key}'\]"):
            plans.parse_plan(
                {
                    "bodies": ["ur5e", "panda"],
                    "experiments": {key: {"seeds": [0]}},
                    "budget": restarted,
                }
            )
    # one restart, the default, is every plan's
    assert all(
        plans.load_plan(name).budget.restarts == 1 for name in ("full", "smoke", "samebody-arm-v5")
    )
    assert plans.load_plan("samebody-arm-v6").budget.restarts == 4


@pytest.mark.parametrize("field", ["task_frame", "encoder_width"])
def test_a_policy_variant_is_refused_for_experiments_that_build_their_own_networks(
    field: str,
) -> None:
    variant = {"base": "full", field: 14}
    plan = plans.parse_plan(
        {
            "bodies": ["go2", "spot"],
            "experiments": {"locomotion": {"seeds": [0]}},
            "budget": variant,
        }
    )
    assert getattr(plan.budget, field) == 14
    for key in ("loo", "graphpolicy"):
        with pytest.raises(plans.PlanError, match=rf"budget.{field}: .*\['{key}'\]"):
            plans.parse_plan(
                {
                    "bodies": ["ur5e", "panda"],
                    "experiments": {key: {"seeds": [0]}},
                    "budget": variant,
                }
            )
