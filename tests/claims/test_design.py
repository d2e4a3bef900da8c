"""The design chooses the resampling (DESIGN §5): the inferred scheme, refusals, few levels."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from calibration.data import claim_data
from gate_service.claims import ClaimData, ClaimRefused, evaluate_claim
from gate_service.claims.design import Design, design_scheme, weaker
from gate_service.claims.frame import build_frame
from schemas import ExperimentSpec
from tests.claims.datasets import claim


def _experiment(unit: list[str], entities: dict[str, str]) -> ExperimentSpec:
    return ExperimentSpec.model_validate(
        {
            "name": "design.v1",
            "unit_keys": unit,
            "replicate_key": "seed",
            "measures": {"y": {"type": "real"}},
            "covariates": {"x": "real"},
            "entities": entities,
        }
    )


def _data(experiment: ExperimentSpec, units: list[dict[str, str]], seed: int = 0) -> ClaimData:
    rng = np.random.default_rng(seed)
    rows = [(u, None, {"y": float(rng.normal())}, {"x": float(rng.normal())}) for u in units]
    return claim_data(experiment, rows)


def _pairs(bodies: int, targets: int | None = None) -> list[dict[str, str]]:
    if targets is None:
        return [
            {"source": f"b{s}", "target": f"b{t}"}
            for s in range(bodies)
            for t in range(bodies)
            if s != t
        ]
    return [{"source": f"s{s}", "target": f"t{t}"} for s in range(bodies) for t in range(targets)]


PAIRS = _experiment(["source", "target"], {"source": "body", "target": "body"})
TWO_SETS = _experiment(["source", "target"], {"source": "policy", "target": "body"})
UNDECLARED = _experiment(["source", "target"], {})
PER_K = _experiment(["target", "k"], {"target": "body"})
ONE_ROLE = _experiment(["target"], {"target": "body"})


def _association(**fields: Any) -> Any:
    return claim(
        kind="association",
        experiment="design.v1",
        outcome="y",
        x={"covariate": "x"},
        n_boot=200,
        **fields,
    )


def _design(experiment: ExperimentSpec, units: list[dict[str, str]]) -> Design:
    spec = _association()
    return design_scheme(build_frame(spec, _data(experiment, units)))


def test_ordered_pairs_over_one_entity_set_are_shared() -> None:
    design = _design(PAIRS, _pairs(6))
    assert (design.kind, design.keys) == ("shared", ("source", "target"))
    assert "one entity set (body)" in design.reason


def test_pairs_without_declared_kinds_are_shared_when_their_levels_are_one_set() -> None:
    assert _design(UNDECLARED, _pairs(6)).kind == "shared"
    assert _design(UNDECLARED, _pairs(6, 7)).kind == "crossed"


def test_two_roles_over_different_sets_are_crossed() -> None:
    design = _design(TWO_SETS, _pairs(6, 7))
    assert (design.kind, design.keys) == ("crossed", ("source", "target"))
    assert "'source' (6 levels) and 'target' (7 levels)" in design.reason


def test_several_units_per_entity_cluster_by_it_and_fixed_conditions_are_no_role() -> None:
    units = [{"target": f"t{t}", "k": str(k)} for t in range(6) for k in (1, 2, 6)]
    design = _design(PER_K, units)
    assert (design.kind, design.keys) == ("cluster", ("target",))
    assert "6 levels, up to 3 units each" in design.reason


def test_one_unit_per_entity_is_iid() -> None:
    assert _design(ONE_ROLE, [{"target": f"t{t}"} for t in range(8)]).kind == "iid"


def test_a_role_with_one_level_is_a_constant() -> None:
    # one target: its sources each appear once, so nothing groups
    units = [{"source": f"b{s}", "target": "b0"} for s in range(1, 9)]
    assert _design(PAIRS, units).kind == "iid"


@pytest.mark.parametrize(
    ("kind", "keys", "design", "expected"),
    [
        ("iid", (), Design("shared", ("source", "target"), ""), True),
        ("cluster", ("target",), Design("shared", ("source", "target"), ""), True),
        ("crossed", ("source", "target"), Design("shared", ("source", "target"), ""), True),
        ("shared", ("source", "target"), Design("shared", ("source", "target"), ""), False),
        ("cluster", ("target",), Design("crossed", ("source", "target"), ""), True),
        ("shared", ("source", "target"), Design("crossed", ("source", "target"), ""), False),
        ("stratified", ("target",), Design("cluster", ("target",), ""), True),
        ("cluster", ("source",), Design("cluster", ("target",), ""), True),
        ("cluster", ("target",), Design("cluster", ("target",), ""), False),
        ("iid", (), Design("iid", (), ""), False),
    ],
)
def test_weaker(kind: str, keys: tuple[str, ...], design: Design, expected: bool) -> None:
    assert weaker(kind, keys, design) is expected


def test_a_claim_without_a_scheme_gets_the_design_and_records_why() -> None:
    evaluation = evaluate_claim(_association(), _data(PAIRS, _pairs(8)))
    boot = evaluation.bootstrap
    assert boot is not None
    assert (boot.scheme, boot.keys, boot.chosen_by) == ("shared", ("source", "target"), "design")
    assert boot.design is not None and boot.design.startswith("shared over ['source', 'target']")
    assert evaluation.n_clusters == 8


def test_a_stated_weaker_scheme_is_refused_naming_the_design() -> None:
    spec = _association(bootstrap={"scheme": "iid", "keys": []})
    with pytest.raises(
        ClaimRefused,
        match=r"bootstrap.scheme: iid is weaker .* shared over "
        r"\['source', 'target'\].*scheme_exception",
    ):
        evaluate_claim(spec, _data(PAIRS, _pairs(8)))
    crossed = _association(bootstrap={"scheme": "crossed", "keys": ["source", "target"]})
    with pytest.raises(ClaimRefused, match="crossed over"):
        evaluate_claim(crossed, _data(PAIRS, _pairs(8)))


def test_a_scheme_exception_lets_a_weaker_scheme_run_and_is_shown() -> None:
    spec = _association(bootstrap={"scheme": "iid", "keys": []}, scheme_exception="a demo")
    evaluation = evaluate_claim(spec, _data(PAIRS, _pairs(8)))
    assert evaluation.scheme_exception == "a demo"
    assert evaluation.bootstrap is not None and evaluation.bootstrap.chosen_by == "spec"
    assert evaluation.bootstrap.scheme == "iid"
    assert any("weaker than the design's" in w for w in evaluation.warnings)


def test_a_design_key_with_too_few_levels_is_inconclusive_whatever_is_stated() -> None:
    data = _data(TWO_SETS, _pairs(4, 12))  # 4 sources x 12 targets
    for fields in (
        {},
        {"bootstrap": {"scheme": "cluster", "keys": ["target"]}, "scheme_exception": "x"},
    ):
        evaluation = evaluate_claim(_association(**fields), data)
        assert evaluation.verdict == "inconclusive"
        assert evaluation.reason.startswith("4 levels of 'source': the design is crossed")


def test_shared_with_four_bodies_is_inconclusive() -> None:
    evaluation = evaluate_claim(_association(), _data(PAIRS, _pairs(4)))
    assert evaluation.verdict == "inconclusive"
    assert evaluation.reason.startswith("4 levels shared by 'source' and 'target': the design is shared")


def test_the_inferred_scheme_is_deterministic() -> None:
    data = _data(PAIRS, _pairs(8))
    first = evaluate_claim(_association(), data).model_dump_json()
    assert evaluate_claim(_association(), data).model_dump_json() == first


def test_disjoint_roles_of_one_kind_are_crossed_not_shared() -> None:
    # 4 source bodies that are never targets, 12 targets that are never sources
    design = _design(PAIRS, _pairs(4, 12))
    assert (design.kind, design.keys) == ("crossed", ("source", "target"))
