"""docs/claims.md, section "Spec fields": every YAML example is one the gate accepts and
does what the text says.

Each claims-file example is loaded with ``gate check``'s loader (defaults merged),
registered against the synthetic producer's experiments (the checks ``POST /claims``
runs) and evaluated on the rows of its ``planted`` plan, and must give its ``expect``.
The experiment and entity examples must be what the producer registers; the "posted as"
example must be what the loader makes of the file before it; every refusal the section
quotes must be the gate's message for that case.
"""

from __future__ import annotations

import json
import re
from collections import defaultdict
from functools import cache
from pathlib import Path
from typing import Any

import pytest
import yaml

from gate_service.claims import ClaimData, ClaimRefused, RawRow, evaluate_claim
from gate_service.claims import validate_against_experiment as register
from gate_service.cli.check import CLAIMS, load_claims
from gate_service.cli.errors import CommandError
from gate_service.units import collapse
from producers.synthetic import BODY_KIND, EXPERIMENTS, SyntheticProducer
from schemas import Entity, ExperimentSpec
from schemas.verdicts import Evaluation
from tests.utils.paths import REPO

DOC = REPO / "docs" / "claims.md"
PLAN = "planted"
SPECS = {spec.name: spec for spec in EXPERIMENTS}


def section() -> str:
    text = DOC.read_text()
    start = text.index("\n## Spec fields\n")
    end = text.find("\n## ", start + 1)
    return text[start:] if end < 0 else text[start:end]


def blocks() -> list[Any]:
    return [yaml.safe_load(b) for b in re.findall(r"```yaml\n(.*?)```", section(), re.S)]


def claim_files() -> list[dict[str, Any]]:
    return [b for b in blocks() if isinstance(b, dict) and "claims" in b]


def examples() -> list[tuple[int, str]]:
    return [(i, c["name"]) for i, f in enumerate(claim_files()) for c in f["claims"]]


@cache
def planted() -> tuple[dict[str, list[RawRow]], dict[str, dict[str, Any]]]:
    producer = SyntheticProducer()
    rows: dict[str, list[RawRow]] = defaultdict(list)
    for item in producer.work(PLAN):
        for row in producer.run(item):
            rows[item.experiment].append(
                RawRow(dict(row.unit), row.replicate, dict(row.measures), dict(row.covariates))
            )
    bodies = {e.name: dict(e.attributes) for e in producer.entities(PLAN)}
    return dict(rows), bodies


def claim_data(experiment: str, *, entities: bool = True) -> ClaimData:
    """The planted plan's rows of `experiment`, collapsed as the store collapses them."""
    spec = SPECS[experiment]
    rows, bodies = planted()
    records = [
        (
            json.dumps([r.unit[k] for k in spec.unit_keys]),
            "" if r.replicate is None else str(r.replicate),
            json.dumps(dict(r.measures)),
            json.dumps(dict(r.covariates)),
        )
        for r in rows[experiment]
    ]
    return ClaimData(
        experiment=spec,
        table=collapse(spec, records),
        rows=tuple(rows[experiment]),
        entities={BODY_KIND: bodies} if entities else {},
    )


def loaded(index: int, tmp_path: Path) -> list[dict[str, Any]]:
    path = tmp_path / f"example-{index}.yaml"
    path.write_text(yaml.safe_dump(claim_files()[index]))
    return load_claims(path)


@cache
def verdict(name: str) -> Evaluation:
    """The evaluation of the section's example claim `name` (defaults merged)."""
    for file in claim_files():
        defaults = file.get("defaults") or {}
        for claim in file["claims"]:
            if claim["name"] == name:
                spec = CLAIMS.validate_python({**defaults, **claim})
                return evaluate_claim(spec, claim_data(spec.experiment))
    raise KeyError(name)


def test_the_section_has_an_example_of_every_field() -> None:
    headings = re.findall(r"^### (.+)$", section(), re.M)
    assert [h.split(":")[0] for h in headings] == [
        "`where`", "`unit` and `unit_exception`", "`requires` and `requires_measure`",
        "`requires", "`entities`", "`diversity` (contrast)", "`defaults`",
    ]  # the fourth is "`requires: [{control: NAME}]`: ...", split at its first colon
    used = {key for f in claim_files() for c in f["claims"] for key in c}
    assert {"where", "unit", "unit_exception", "requires", "requires_measure",
            "diversity"} <= used
    assert sum(1 for f in claim_files() if "defaults" in f) == len(claim_files())
    kinds = [b for b in blocks() if isinstance(b, dict) and ("unit_keys" in b or "attributes" in b)]
    assert len(kinds) == 2  # the experiment and the entity of the entities example


@pytest.mark.parametrize(("index", "name"), examples(), ids=[name for _, name in examples()])
def test_every_example_is_accepted_and_gives_its_expected_verdict(
    index: int, name: str, tmp_path: Path
) -> None:
    (claim,) = [c for c in loaded(index, tmp_path) if c["name"] == name]
    assert "expect" in claim, "every example states the verdict it gives"
    spec = CLAIMS.validate_python(claim)
    register(spec, SPECS[spec.experiment])  # what POST /claims checks before evaluating
    evaluation = evaluate_claim(spec, claim_data(spec.experiment))
    assert evaluation.verdict == claim["expect"], evaluation.reason


def test_where_keeps_the_units_the_text_counts() -> None:
    assert verdict("distance-law-arm-targets").n_units == 280
    assert verdict("distance-law-six-targets-across-classes").n_units == 116


def test_unit_and_its_exception_are_reported() -> None:
    targets = verdict("scratch-success-predicts-target-gain")
    assert targets.unit == ("target",) and targets.n_units == 29
    assert targets.unit_exception and targets.unit_exception.startswith("a claim about target")
    seeds = verdict("diversity-per-seed-clustered")
    assert seeds.unit == ("heldout", "k", "seed")
    assert (seeds.n_units, seeds.n_clusters) == (21, 7)


def test_the_guard_tests_what_the_text_says() -> None:
    scratch = verdict("distance-law-where-the-body-matters").tests["homogeneity"]
    assert (scratch["measure"], scratch["by"], scratch["method"], scratch["df"]) == (
        "success_scratch", "target", "chi2", 28
    )
    assert scratch["p"] < 0.05
    heldout = verdict("diversity-where-held-out-bodies-differ").tests["homogeneity"]
    assert (heldout["measure"], heldout["by"], heldout["n_groups"]) == (
        "success_fewshot", "heldout", 7
    )
    one = verdict("distance-law-on-one-target")
    assert one.tests["homogeneity"]["verdict_without_guard"] == "pass"
    assert one.reason == (
        "morphology_varies: 1 target only; showing that success_scratch differs across "
        "targets needs at least 2"
    )
    assert " ".join(one.reason.split()) in " ".join(section().split())


def test_the_entity_examples_are_what_the_producer_registers() -> None:
    experiment, entity = [
        b for b in blocks() if isinstance(b, dict) and ("unit_keys" in b or "attributes" in b)
    ]
    assert ExperimentSpec.model_validate(experiment) == SPECS["synthetic.pairwise.v1"]
    shown = Entity.model_validate(entity)
    _, bodies = planted()
    real = bodies[shown.name]
    assert shown.kind == SPECS["synthetic.pairwise.v1"].entities["target"]
    assert shown.attributes["class"] == real["class"]
    assert shown.attributes["features"] == {
        name: round(value, 3) for name, value in real["features"].items()
    }


def test_the_claims_read_the_entities_as_the_text_says() -> None:
    features = verdict("features-and-distance-beat-the-baselines")
    baselines = {b.name: b for b in features.baselines}
    assert baselines["target_prior"].value is not None
    assert baselines["class_bit"].value is not None
    within = verdict("distance-beats-the-baselines-within-class").tests["within_class"]
    assert (within["class"], within["n_units"]) == ("arm", 280) and within["ci"][0] > 0


def test_the_volume_guard_reports_equal_budgets() -> None:
    assert verdict("diversity-helps-at-fixed-budget").tests["volume_control"] == {
        "budget": "total_episodes", "equal": True, "n_pairs": 7
    }
    assert verdict("more-episodes-help").tests.get("volume_control") is None


def test_the_posted_claims_are_the_merged_file(tmp_path: Path) -> None:
    shown = [b for b in blocks() if isinstance(b, list)]
    assert len(shown) == 1
    files = claim_files()
    (index,) = [
        i for i, f in enumerate(files)
        if [c["name"] for c in f["claims"]] == [c["name"] for c in shown[0]]
    ]
    assert loaded(index, tmp_path) == shown[0]
    assert re.search(r"```yaml\n# posted as\n", section())


def _quoted(message: str) -> str:
    """A refusal as the section quotes it, '(...)' standing for the rest of the detail."""
    return " ".join(message.split())


def _matches(quote: str, message: str) -> bool:
    pattern = ".*".join(re.escape(part) for part in _quoted(quote).split("(...)"))
    return re.fullmatch(pattern, " ".join(message.split())) is not None


def _refusal(claim: dict[str, Any], *, evaluate: bool = False, entities: bool = True) -> str:
    spec = CLAIMS.validate_python({"n_boot": 1000, **claim})
    with pytest.raises(ClaimRefused) as refused:
        register(spec, SPECS[spec.experiment])
        if evaluate:
            evaluate_claim(spec, claim_data(spec.experiment, entities=entities))
    return str(refused.value)


DISTANCE = {
    "name": "q", "kind": "association", "experiment": "synthetic.pairwise.v1",
    "outcome": "transfer_gain", "x": {"covariate": "distance"},
}
DIVERSITY = {
    "name": "q", "kind": "contrast", "experiment": "synthetic.diversity.v1",
    "outcome": "success_fewshot", "factor": "k", "levels": [6, 1], "paired_by": ["heldout"],
    "direction": "greater",
}
REFUSALS = [
    (
        {**DISTANCE, "where": {"success_scratch": 0.5}}, False, True,
        "where.success_scratch: 'success_scratch' is not a unit key or covariate of "
        "'synthetic.pairwise.v1' (...)",
    ),
    (
        {**DISTANCE, "x": {"measure": "success_scratch"}, "unit": ["target"]}, False, True,
        "unit_exception: the unit ['target'] differs from the experiment's unit keys "
        "['source', 'target']; a different unit needs a stated unit_exception",
    ),
    (
        {**DISTANCE, "unit": ["target"], "unit_exception": "targets"}, True, True,
        "distance: 'distance' is not constant within the claim's unit ['target'] (unit b00)",
    ),
    (
        {"name": "q", "kind": "contrast", "experiment": "synthetic.samebody.v1",
         "measures": ["gain_same", "gain_cross"], "requires": ["morphology_varies"]},
        False, True,
        "requires: morphology_varies needs the experiment's roles.target (or roles.heldout): "
        "experiment 'synthetic.samebody.v1' declares no roles",
    ),
    (
        {"name": "q", "kind": "beats_baseline", "experiment": "synthetic.diversity.v1",
         "outcome": "success_fewshot", "predictor": {"model": "ridge"}}, False, True,
        "predictor.features: 'pair_difference' needs an entity-mapped roles.target; ...",
    ),
    (
        {"name": "q", "kind": "beats_baseline", "experiment": "synthetic.pairwise.v1",
         "outcome": "transfer_gain",
         "predictor": {"model": "ridge", "features": ["target.f0", "source.f0", "distance"]}},
        True, False,
        "entities.synthetic_body.b00: unknown entity (named by unit key 'target')",
    ),
    (
        DIVERSITY, False, True,
        "volume_control: a contrast over the diversity factor 'k' is volume-confounded unless "
        "it declares volume_control: {budget: <measure or covariate>} and the compared arms "
        "have equal budget",
    ),
    (
        {**DIVERSITY, "experiment": "synthetic.diversity_uncontrolled.v1",
         "volume_control": {"budget": "total_episodes"}}, True, True,
        "volume_control.budget: 'total_episodes' differs between k = 6 and k = 1 in 7 of 7 "
        "pairs (...); the contrast is volume-confounded",
    ),
]


@pytest.mark.parametrize(("claim", "evaluate", "entities", "quote"), REFUSALS,
                         ids=[q.split(":")[0] for *_, q in REFUSALS])
def test_every_quoted_refusal_is_the_gates(
    claim: dict[str, Any], evaluate: bool, entities: bool, quote: str
) -> None:
    message = _refusal(claim, evaluate=evaluate, entities=entities)
    assert _matches(quote.replace("; ...", "; (...)"), message), message
    text = " ".join(section().replace("`", "").split())
    assert _quoted(quote) in text, quote


def test_the_quoted_defaults_error_is_the_loaders(tmp_path: Path) -> None:
    path = tmp_path / "claims.yaml"
    path.write_text(yaml.safe_dump({"defaults": {"margin": 0.1}, "claims": [DISTANCE]}))
    with pytest.raises(CommandError) as error:
        load_claims(path)
    assert str(error.value) == f"{path}: claim q: association.margin: Extra inputs are not permitted"
    assert "claims.yaml: claim <name>: association.margin: Extra inputs are not permitted" in (
        " ".join(section().replace("`", "").split())
    )


def test_where_matching_nothing_is_inconclusive_as_quoted() -> None:
    spec = CLAIMS.validate_python({**DISTANCE, "where": {"target": "nobody"}, "n_boot": 1000})
    evaluation = evaluate_claim(spec, claim_data(spec.experiment))
    assert evaluation.verdict == "inconclusive"
    assert evaluation.reason == 'no units match where {"target": "nobody"}: there is nothing to evaluate'
    assert evaluation.reason in section()
