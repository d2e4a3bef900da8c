"""Worked request bodies for /docs: one claim of each kind (DESIGN §10), offered as
``openapi_examples`` on ``POST /claims``. Tests validate each against ``ClaimSpec``."""

from __future__ import annotations

from typing import Any

_CLAIMS: tuple[tuple[str, str, dict[str, Any]], ...] = (
    (
        "beats_baseline",
        "a model's prediction of transfer gain against every trivial baseline",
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
            "n_boot": 10000,
            "seed": 0,
            "alpha": 0.05,
            "expect": "fail",
        },
    ),
    (
        "association",
        "a pairwise law: transfer gain falls with morphology distance",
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
    ),
    (
        "best_of",
        "the best of several model predictors, its selection accounted for (Bonferroni)",
        {
            "name": "within-arm-best-of-three",
            "kind": "best_of",
            "experiment": "embodiment.loo.v1",
            "outcome": "transfer_gain",
            "where": {"target_class": "arm"},
            "candidates": [
                {"label": "ridge-all13", "model": "ridge", "features": "target"},
                {"label": "knn-all13", "model": "knn", "features": "target"},
                {"label": "rf-all13", "model": "random_forest", "features": "target"},
            ],
            "metric": "spearman",
            "direction": "positive",
            "bootstrap": {"scheme": "iid", "keys": []},
        },
    ),
    (
        "contrast_levels",
        "contrast of two levels of a factor: six sources vs one at a fixed episode budget",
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
    ),
    (
        "contrast_measures",
        "contrast of two measures of one unit, on a declared non-default unit",
        {
            "name": "same-body-beats-cross-body",
            "kind": "contrast",
            "experiment": "embodiment.samebody.v1",
            "measures": ["gain_same", "gain_cross"],
            "direction": "greater",
            "unit": ["seed"],
            "unit_exception": "assay sensitivity on a fixed three-arm suite",
        },
    ),
    (
        "flatness",
        "a scaling curve over k that must be a law, not a ceiling",
        {
            "name": "diversity-scaling-law",
            "kind": "flatness",
            "experiment": "embodiment.diversity_uncontrolled.v1",
            "outcome": "success_fewshot",
            "x": "k",
            "curve_by": "heldout",
            "flat_range": 0.06,
            "allowance": 0.3333,
        },
    ),
    (
        "overdispersion",
        "sources differ beyond binomial evaluation noise",
        {
            "name": "sources-differ-beyond-noise",
            "kind": "overdispersion",
            "experiment": "embodiment.pairwise.v1",
            "outcome": "success_transfer",
            "group_by": "target",
        },
    ),
    (
        "variance_components",
        "descriptive: target, source and interaction shares of the variance",
        {
            "name": "transfer-gain-variance",
            "kind": "variance_components",
            "experiment": "embodiment.pairwise.v1",
            "outcome": "transfer_gain",
            "factors": ["target", "source"],
        },
    ),
)

#: ``Body(openapi_examples=CLAIM_EXAMPLES)`` of ``POST /claims``
CLAIM_EXAMPLES: dict[str, Any] = {
    key: {"summary": summary, "value": value} for key, summary, value in _CLAIMS
}
