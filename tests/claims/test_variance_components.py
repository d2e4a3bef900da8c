"""Variance components: descriptive shares and the ANOVA over replicates."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gate_service.claims import evaluate_claim
from gate_service.stats import one_way_anova, two_way_variance_decomposition
from producers.synthetic import PAIRWISE
from producers.synthetic.models import PairwiseConfig
from tests.claims.datasets import claim, pairwise


def _spec(**fields):
    base = dict(
        kind="variance_components",
        experiment=PAIRWISE,
        outcome="transfer_gain",
        factors=["target", "source"],
    )
    return claim(**{**base, **fields})


def test_shares_and_anova() -> None:
    data = pairwise(PairwiseConfig(n_bodies=8, seeds=3, source_sd=1.0, interaction_sd=0.3))
    evaluation = evaluate_claim(_spec(outcome="success_transfer"), data)
    assert evaluation.verdict == "descriptive"
    units = data.table.units
    y = np.array([u.measures["success_transfer"] for u in units])
    reference = two_way_variance_decomposition(
        y, np.array([u.unit["target"] for u in units]), np.array([u.unit["source"] for u in units])
    )
    shares = evaluation.tests["variance_components"]["shares"]
    assert shares["target"] == pytest.approx(reference.share_target)
    assert shares["source"] == pytest.approx(reference.share_source)
    assert shares["interaction"] is None
    assert shares["target"] + shares["source"] + shares["residual"] == pytest.approx(1.0)
    assert evaluation.metric is not None and evaluation.metric.name == "share_target"
    assert data.rows is not None
    rows_y = np.array([r.measures["success_transfer"] for r in data.rows])
    groups = np.array([f"{r.unit['source']}/{r.unit['target']}" for r in data.rows])
    anova = one_way_anova(rows_y, groups)
    assert evaluation.tests["anova"]["F"] == pytest.approx(anova.statistic)
    assert evaluation.tests["anova"]["df"] == [55, 112]
    assert evaluation.tests["anova"]["p"] == pytest.approx(anova.p)
    assert evaluation.reason.startswith("target explains ")
    assert "source" in evaluation.reason and "over 56 units" in evaluation.reason


def test_without_rows_there_is_no_anova() -> None:
    data = pairwise(PairwiseConfig(n_bodies=6, seeds=2))
    evaluation = evaluate_claim(_spec(), dataclasses.replace(data, rows=None))
    assert evaluation.verdict == "descriptive"
    assert "anova" not in evaluation.tests


def test_constant_outcome_is_descriptive_without_nan() -> None:
    evaluation = evaluate_claim(_spec(outcome="n_eval"), pairwise(PairwiseConfig(n_bodies=6)))
    assert evaluation.verdict == "descriptive"
    assert "constant" in evaluation.reason
    assert evaluation.tests["variance_components"]["shares"]["target"] is None
    assert evaluation.tests["anova"]["F"] is None
