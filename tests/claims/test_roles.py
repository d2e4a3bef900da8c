"""Declared roles: baselines read only what the experiment names, and say what is missing."""

from __future__ import annotations

from dataclasses import replace

import pytest
from pydantic import ValidationError

from gate_service.claims import evaluate_claim
from gate_service.claims.roles import LEGACY_ROLES, roles_of
from gate_service.db.experiments import spec_hash
from gate_service.hashing import content_hash
from producers.synthetic import PAIRWISE
from producers.synthetic.models import PairwiseConfig
from schemas import ExperimentSpec
from tests.claims.datasets import SPECS, claim, pairwise

N_BOOT = 400
PAIR_ROLES = {
    "source": "source",
    "target": "target",
    "scratch": "success_scratch",
    "class": "class",
}


def _data(name: str, roles: dict[str, str] | None):
    data = pairwise(PairwiseConfig(n_bodies=8, seeds=2, distance_slope=-0.8, interaction_sd=0.2))
    body = SPECS[PAIRWISE].model_dump(mode="json", by_alias=True)
    body.update(name=name, roles=roles)
    return replace(data, experiment=ExperimentSpec.model_validate(body))


def _skips(evaluation) -> tuple[str, ...]:
    """The warnings about baselines (the scheme adds its own on this crossed design)."""
    return tuple(w for w in evaluation.warnings if w.startswith(("baseline ", "check ")))


def _claim(experiment: str):
    return claim(
        kind="beats_baseline",
        experiment=experiment,
        outcome="transfer_gain",
        predictor={"covariate": "distance", "sign": -1},
        n_boot=N_BOOT,
        bootstrap={"scheme": "cluster", "keys": ["target"]},
        scheme_exception="these tests are of the roles, not of the scheme",
    )


def test_keys_named_target_and_source_get_no_role_from_their_names() -> None:
    data = _data("mine.pairs.v1", None)
    assert roles_of(data.experiment).model_dump(exclude_none=True) == {}
    evaluation = evaluate_claim(_claim("mine.pairs.v1"), data)
    assert evaluation.verdict == "inconclusive"
    assert evaluation.reason.startswith(
        "none of the listed baselines (target_prior, scratch_only, class_bit) applies"
    )
    declares = "experiment 'mine.pairs.v1' declares no roles"
    assert _skips(evaluation) == (
        f"baseline target_prior skipped: needs the target's features: {declares}",
        f"baseline scratch_only skipped: needs a scratch measure: {declares} (or name the "
        "claim's requires_measure)",
        f"baseline class_bit skipped: no target class: {declares}",
    )
    within = next(b for b in evaluation.baselines if b.name == "within_class")
    assert within.note == (
        f"not computed: no target class: {declares}; a check, not a competing predictor"
    )
    assert "None (n = 0)" not in (within.note or "")


def test_declared_roles_give_what_the_legacy_mapping_gave() -> None:
    legacy = evaluate_claim(_claim(PAIRWISE), _data(PAIRWISE, None))
    declared = evaluate_claim(_claim("mine.pairs.v1"), _data("mine.pairs.v1", PAIR_ROLES))
    assert declared.verdict == legacy.verdict == "pass"
    assert declared.baselines == legacy.baselines
    assert (declared.estimate, declared.ci, declared.warnings) == (
        legacy.estimate,
        legacy.ci,
        legacy.warnings,
    )
    assert _skips(declared) == ()


def test_roles_under_other_names_are_read() -> None:
    """A role names any key, measure or covariate: here the class is a covariate."""
    roles = {"source": "source", "target": "target", "scratch": "success_scratch"}
    evaluation = evaluate_claim(
        _claim("mine.pairs.v1"), _data("mine.pairs.v1", {**roles, "class": "target_class"})
    )
    values = {b.name: b.value for b in evaluation.baselines}
    assert values["class_bit"] is not None and values["target_prior"] is not None
    no_class = evaluate_claim(_claim("mine.pairs.v1"), _data("mine.pairs.v1", roles))
    assert _skips(no_class) == (
        "baseline class_bit skipped: no target class: experiment 'mine.pairs.v1' declares "
        "no roles.class",
    )
    assert no_class.verdict in ("pass", "fail")  # two listed baselines still apply


@pytest.mark.parametrize(
    ("roles", "message"),
    [
        ({"target": "body"}, "roles.target: 'body' is not a unit key (expected one of"),
        ({"heldout": "seed"}, "roles.heldout: 'seed' is not a unit key"),
        ({"scratch": "distance"}, "roles.scratch: 'distance' is not a measure"),
        (
            {"class": "kind"},
            "roles.class: 'kind' is not a covariate, and no target key with an entity kind",
        ),
        ({"targte": "target"}, "roles.targte"),
    ],
)
def test_a_role_that_names_nothing_is_refused_naming_it(
    roles: dict[str, str], message: str
) -> None:
    body = SPECS[PAIRWISE].model_dump(mode="json", by_alias=True)
    body.update(roles=roles, entities={})
    with pytest.raises(ValidationError, match=message.replace("(", r"\(")):
        ExperimentSpec.model_validate(body)


def test_a_spec_without_roles_keeps_its_hash() -> None:
    spec = SPECS[PAIRWISE]
    body = spec.model_dump(mode="json")
    del body["roles"]
    assert spec_hash(spec) == content_hash(body)
    declared = spec.model_copy(update={"roles": roles_of(spec)})
    assert spec_hash(declared) != spec_hash(spec)


def test_legacy_roles_name_only_what_the_spec_has() -> None:
    """A legacy name whose spec lacks a mapped key gets no such role (not a broken one)."""
    spec = ExperimentSpec.model_validate(
        {
            "name": "embodiment.diversity.v1",
            "unit_keys": ["heldout", "k"],
            "measures": {"y": {"type": "real"}},
        }
    )
    assert LEGACY_ROLES[spec.name].target == "target"
    assert roles_of(spec).model_dump(exclude_none=True) == {}
