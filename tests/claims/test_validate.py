"""Registration-time refusals: each names its field."""

from __future__ import annotations

from typing import Any

import pytest

from gate_service.claims import ClaimRefused, validate_against_experiment
from producers.synthetic import DIVERSITY, PAIRWISE, SAMEBODY
from schemas import ExperimentSpec
from tests.claims.datasets import SPECS, claim
from tests.utils.factories import PAIRWISE as EMBODIMENT_PAIRWISE

EMBODIMENT = ExperimentSpec.model_validate(EMBODIMENT_PAIRWISE)
DIVERSITY_EMBODIMENT = ExperimentSpec.model_validate(
    {
        "name": "embodiment.diversity.v1",
        "unit_keys": ["heldout", "k"],
        "replicate_key": "seed",
        "measures": {
            "success_fewshot": {"type": "proportion", "trials": "n_eval"},
            "n_eval": {"type": "count"},
            "total_episodes": {"type": "count"},
        },
    }
)
SAMEBODY_EMBODIMENT = ExperimentSpec.model_validate(
    {
        "name": "embodiment.samebody.v1",
        "unit_keys": ["arm"],
        "replicate_key": "seed",
        "measures": {"gain_same": {"type": "real"}, "gain_cross": {"type": "real"}},
    }
)

#: The claims of DESIGN §10, which must validate against their experiments.
DESIGN_CLAIMS: list[tuple[dict[str, Any], ExperimentSpec]] = [
    (
        {
            "name": "distance-beats-target-prior",
            "kind": "beats_baseline",
            "experiment": "embodiment.pairwise.v1",
            "outcome": "transfer_gain",
            "predictor": {
                "model": "ridge",
                "features": "pair_difference",
                "cv": "leave_one_unit_out",
            },
            "baselines": ["target_prior", "scratch_only", "class_bit"],
            "metric": "spearman",
            "margin": 0.0,
            "bootstrap": {"scheme": "cluster", "keys": ["target"]},
        },
        EMBODIMENT,
    ),
    (
        {
            "name": "pairwise-law-distance",
            "kind": "association",
            "experiment": "embodiment.pairwise.v1",
            "outcome": "transfer_gain",
            "x": {"covariate": "distance"},
            "metric": "spearman",
            "direction": "negative",
            "bootstrap": {"scheme": "crossed", "keys": ["source", "target"]},
        },
        EMBODIMENT,
    ),
    (
        {
            "name": "diversity-helps-at-fixed-budget",
            "kind": "contrast",
            "experiment": "embodiment.diversity.v1",
            "outcome": "success_fewshot",
            "factor": "k",
            "levels": [6, 1],
            "paired_by": ["heldout"],
            "direction": "greater",
            "volume_control": {"budget": "total_episodes"},
        },
        DIVERSITY_EMBODIMENT,
    ),
    (
        {
            "name": "same-body-beats-cross-body",
            "kind": "contrast",
            "experiment": "embodiment.samebody.v1",
            "measures": ["gain_same", "gain_cross"],
            "direction": "greater",
            "unit": ["seed"],
            "unit_exception": "assay sensitivity on a fixed three-arm suite",
        },
        SAMEBODY_EMBODIMENT,
    ),
    (
        {
            "name": "sources-differ-beyond-noise",
            "kind": "overdispersion",
            "experiment": "embodiment.pairwise.v1",
            "outcome": "success_transfer",
            "group_by": "target",
        },
        EMBODIMENT,
    ),
    (
        {
            "name": "transfer-gain-variance",
            "kind": "variance_components",
            "experiment": "embodiment.pairwise.v1",
            "outcome": "transfer_gain",
            "factors": ["target", "source"],
        },
        EMBODIMENT,
    ),
]


@pytest.mark.parametrize(
    ("fields", "experiment"), DESIGN_CLAIMS, ids=[f["name"] for f, _ in DESIGN_CLAIMS]
)
def test_design_claims_validate(fields: dict[str, Any], experiment: ExperimentSpec) -> None:
    validate_against_experiment(claim(**fields), experiment)


PAIR = {
    "kind": "association",
    "experiment": PAIRWISE,
    "outcome": "transfer_gain",
    "x": {"covariate": "distance"},
}

REFUSED: list[tuple[dict[str, Any], str, str]] = [
    ({**PAIR, "experiment": "other.v1"}, PAIRWISE, r"^experiment:"),
    ({**PAIR, "outcome": "nope"}, PAIRWISE, r"^outcome: 'nope' is not a measure"),
    ({**PAIR, "x": {"covariate": "nope"}}, PAIRWISE, r"^x\.covariate:"),
    ({**PAIR, "x": {"covariate": "target_class"}}, PAIRWISE, r"^x\.covariate: .*category"),
    ({**PAIR, "x": {"measure": "transfer_gain"}}, PAIRWISE, r"^x\.measure: .*same"),
    ({**PAIR, "unit": ["target"]}, PAIRWISE, r"^unit_exception: the unit \['target'\]"),
    ({**PAIR, "unit": ["seed", "target"]}, PAIRWISE, r"^unit_exception:"),
    ({**PAIR, "unit": ["colour"], "unit_exception": "x"}, PAIRWISE, r"^unit: \['colour'\]"),
    ({**PAIR, "where": {"colour": 1}}, PAIRWISE, r"^where\.colour:"),
    ({**PAIR, "where": {"seed": 0}}, PAIRWISE, r"^where\.seed:"),
    (
        {**PAIR, "bootstrap": {"scheme": "cluster", "keys": ["colour"]}},
        PAIRWISE,
        r"^bootstrap\.keys:",
    ),
    (
        {**PAIR, "bootstrap": {"scheme": "cluster", "keys": ["distance"]}},
        PAIRWISE,
        r"^bootstrap\.keys: covariate 'distance' is real",
    ),
    (
        {
            **PAIR,
            "unit": ["target"],
            "unit_exception": "x",
            "bootstrap": {"scheme": "cluster", "keys": ["source"]},
        },
        PAIRWISE,
        r"^bootstrap\.keys: key 'source' varies within",
    ),
    (
        {
            **PAIR,
            "requires": ["morphology_varies"],
            "experiment": SAMEBODY,
            "outcome": "gain_same",
            "x": {"measure": "gain_cross"},
        },
        SAMEBODY,
        r"^requires:",
    ),
    (
        {**PAIR, "requires": ["morphology_varies"], "requires_measure": "nope"},
        PAIRWISE,
        r"^requires_measure:",
    ),
    (
        {
            "kind": "beats_baseline",
            "experiment": SAMEBODY,
            "outcome": "gain_same",
            "predictor": {"model": "ridge", "features": "pair_difference"},
        },
        SAMEBODY,
        r"^predictor\.features: 'pair_difference' needs an entity-mapped roles\.target",
    ),
    (
        {
            "kind": "beats_baseline",
            "experiment": PAIRWISE,
            "outcome": "transfer_gain",
            "predictor": {"model": "ridge", "features": ["nope"]},
        },
        PAIRWISE,
        r"^predictor\.features: 'nope'",
    ),
    (
        {
            "kind": "beats_baseline",
            "experiment": PAIRWISE,
            "outcome": "transfer_gain",
            "predictor": {"model": "ridge", "features": ["colour.f0"]},
        },
        PAIRWISE,
        r"^predictor\.features: 'colour\.f0'",
    ),
    (
        {
            "kind": "beats_baseline",
            "experiment": PAIRWISE,
            "outcome": "transfer_gain",
            "predictor": {"model": "knn", "cv": {"leave_one_group_out": "colour"}},
        },
        PAIRWISE,
        r"^predictor\.cv\.leave_one_group_out:",
    ),
    (
        {
            "kind": "contrast",
            "experiment": DIVERSITY,
            "outcome": "success_fewshot",
            "factor": "k",
            "levels": [6, 1],
            "paired_by": ["heldout"],
        },
        DIVERSITY,
        r"^volume_control: .*volume-confounded",
    ),
    (
        {
            "kind": "contrast",
            "experiment": DIVERSITY,
            "outcome": "success_fewshot",
            "factor": "heldout",
            "levels": ["h0", "h1"],
            "paired_by": ["k"],
            "diversity": True,
        },
        DIVERSITY,
        r"^volume_control: .*volume-confounded",
    ),
    (
        {
            "kind": "contrast",
            "experiment": DIVERSITY,
            "outcome": "success_fewshot",
            "factor": "k",
            "levels": [6, 1],
            "volume_control": {"budget": "nope"},
        },
        DIVERSITY,
        r"^volume_control\.budget:",
    ),
    (
        {
            "kind": "contrast",
            "experiment": DIVERSITY,
            "outcome": "success_fewshot",
            "factor": "k",
            "levels": [6, "6"],
            "volume_control": {"budget": "total_episodes"},
        },
        DIVERSITY,
        r"^levels: the two levels must differ",
    ),
    (
        {
            "kind": "contrast",
            "experiment": DIVERSITY,
            "outcome": "success_fewshot",
            "factor": "k",
            "levels": [6, 1],
            "paired_by": ["k"],
            "volume_control": {"budget": "total_episodes"},
        },
        DIVERSITY,
        r"^paired_by: 'k' is the factor",
    ),
    (
        {"kind": "contrast", "experiment": SAMEBODY, "measures": ["gain_same", "gain_same"]},
        SAMEBODY,
        r"^measures: the two measures must differ",
    ),
    (
        {
            "kind": "flatness",
            "experiment": DIVERSITY,
            "outcome": "success_fewshot",
            "x": "k",
            "curve_by": "heldout",
            "bootstrap": {"scheme": "cluster", "keys": ["heldout"]},
        },
        DIVERSITY,
        r"^bootstrap\.scheme:",
    ),
    (
        {
            "kind": "flatness",
            "experiment": DIVERSITY,
            "outcome": "success_fewshot",
            "x": "k",
            "curve_by": "k",
        },
        DIVERSITY,
        r"^curve_by: must differ",
    ),
    (
        {
            "kind": "overdispersion",
            "experiment": PAIRWISE,
            "outcome": "transfer_gain",
            "group_by": "target",
        },
        PAIRWISE,
        r"^outcome: overdispersion needs a proportion",
    ),
    (
        {
            "kind": "overdispersion",
            "experiment": PAIRWISE,
            "outcome": "success_transfer",
            "group_by": "nope",
        },
        PAIRWISE,
        r"^group_by:",
    ),
    (
        {
            "kind": "variance_components",
            "experiment": PAIRWISE,
            "outcome": "transfer_gain",
            "factors": ["target", "target"],
        },
        PAIRWISE,
        r"^factors: the two factors must differ",
    ),
]


@pytest.mark.parametrize(
    ("fields", "experiment", "message"), REFUSED, ids=[m for _, _, m in REFUSED]
)
def test_refusals_name_the_field(fields: dict[str, Any], experiment: str, message: str) -> None:
    with pytest.raises(ClaimRefused, match=message):
        validate_against_experiment(claim(**fields), SPECS[experiment])


def test_unit_with_the_same_keys_in_another_order_needs_no_exception() -> None:
    validate_against_experiment(claim(**{**PAIR, "unit": ["target", "source"]}), SPECS[PAIRWISE])


def test_seeds_as_units_with_an_exception_is_accepted() -> None:
    validate_against_experiment(
        claim(
            **{
                **PAIR,
                "unit": ["source", "target", "seed"],
                "unit_exception": "why",
                "where": {"seed": 0},
            }
        ),
        SPECS[PAIRWISE],
    )
