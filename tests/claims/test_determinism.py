"""Same spec and data give an equal Evaluation; every Evaluation is strict JSON."""

from __future__ import annotations

import json
from typing import Any

import pytest

from gate_service.claims import ClaimData, Evaluation, evaluate_claim
from producers.synthetic import DIVERSITY, PAIRWISE, SAMEBODY
from producers.synthetic.models import DiversityConfig, PairwiseConfig, SameBodyConfig
from schemas import Verdict
from tests.claims.datasets import claim, diversity, oracle, pairwise, samebody

PAIRS = pairwise(PairwiseConfig(n_bodies=6, seeds=2, distance_slope=-0.5, source_sd=0.3))

CASES: list[tuple[dict[str, Any], ClaimData]] = [
    (
        {
            "kind": "beats_baseline",
            "experiment": PAIRWISE,
            "outcome": "transfer_gain",
            "predictor": {"model": "ridge", "features": "pair_difference"},
            "baselines": ["target_prior", "scratch_only", "class_bit", "within_class"],
            "bootstrap": {"scheme": "cluster", "keys": ["target"], "interval": "bca"},
            "scheme_exception": "the test exercises this scheme on the synthetic pairs",
        },
        PAIRS,
    ),
    (
        {
            "kind": "beats_baseline",
            "experiment": "oracle.v1",
            "outcome": "gain",
            "predictor": {
                "model": "gradient_boosting",
                "features": "target",
                "cv": {"leave_one_group_out": "fold"},
            },
            "seed": 2,
        },
        oracle(12),
    ),
    (
        {
            "kind": "association",
            "experiment": PAIRWISE,
            "outcome": "transfer_gain",
            "x": {"covariate": "distance"},
            "requires": ["morphology_varies"],
            "bootstrap": {"scheme": "crossed", "keys": ["source", "target"]},
            "scheme_exception": "the test exercises this scheme on the synthetic pairs",
        },
        PAIRS,
    ),
    (
        {
            "kind": "contrast",
            "experiment": DIVERSITY,
            "outcome": "success_fewshot",
            "factor": "k",
            "levels": [6, 1],
            "paired_by": ["heldout"],
            "volume_control": {"budget": "total_episodes"},
        },
        diversity(DiversityConfig(heldouts=5, seeds=2)),
    ),
    (
        {"kind": "contrast", "experiment": SAMEBODY, "measures": ["gain_same", "gain_cross"]},
        samebody(SameBodyConfig(seeds=8)),
    ),
    (
        {
            "kind": "flatness",
            "experiment": DIVERSITY,
            "outcome": "success_fewshot",
            "x": "k",
            "curve_by": "heldout",
        },
        diversity(DiversityConfig(heldouts=5, seeds=2)),
    ),
    (
        {
            "kind": "overdispersion",
            "experiment": PAIRWISE,
            "outcome": "success_transfer",
            "group_by": "target",
        },
        PAIRS,
    ),
    (
        {
            "kind": "variance_components",
            "experiment": PAIRWISE,
            "outcome": "transfer_gain",
            "factors": ["target", "source"],
        },
        PAIRS,
    ),
    # degenerate: a constant outcome
    (
        {
            "kind": "association",
            "experiment": PAIRWISE,
            "outcome": "n_eval",
            "x": {"covariate": "distance"},
        },
        PAIRS,
    ),
]


def _json(evaluation: Evaluation) -> str:
    return json.dumps(evaluation.model_dump(mode="json"), allow_nan=False, sort_keys=True)


@pytest.mark.parametrize(("fields", "data"), CASES, ids=[c[0]["kind"] for c in CASES])
def test_deterministic_and_strict_json(fields: dict[str, Any], data: ClaimData) -> None:
    spec = claim(**fields, n_boot=500)
    first, second = evaluate_claim(spec, data), evaluate_claim(spec, data)
    assert first == second
    text = _json(first)
    assert text == _json(second)
    assert json.loads(text) == json.loads(first.model_dump_json())
    for value in (first.estimate, first.p_boot, *(first.ci or ())):
        assert value is None or type(value) is float
    assert type(first.n_units) is int and type(first.n_rows) is int
    verdict = Verdict(
        claim="c",
        claim_version=1,
        kind=fields["kind"],
        spec_hash="sha256:x",
        data_hash=data.table.data_hash,
        gate_version="0",
        evaluated_at="2026-01-01T00:00:00Z",
        **dict(first),
    )
    assert verdict.verdict == first.verdict
    assert Evaluation.model_validate(verdict.model_dump(include=set(Evaluation.model_fields))) == first
