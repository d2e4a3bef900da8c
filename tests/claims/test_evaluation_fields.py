"""The evaluated fields are listed once (`schemas.verdicts.Evaluation`): the evaluator's
`Report` and the `Verdict` take them from there, with no list of their own."""

from __future__ import annotations

import math

import numpy as np

from gate_service.claims.base import Report
from gate_service.verdicts.service import make_verdict
from schemas import Evaluation, Verdict
from schemas.verdicts import (
    BaselineResult,
    BootstrapReport,
    DecisionP,
    MetricValue,
    PowerReport,
    VerdictIdentity,
    VerdictProvenance,
)
from tests.claims.datasets import claim


def test_verdict_is_identity_then_evaluation_then_provenance() -> None:
    identity = list(VerdictIdentity.model_fields)
    evaluated = list(Evaluation.model_fields)
    provenance = list(VerdictProvenance.model_fields)
    assert list(Verdict.model_fields) == identity + evaluated + provenance
    assert not set(identity) & set(evaluated) and not set(evaluated) & set(provenance)
    assert issubclass(Verdict, Evaluation)
    for name in evaluated:  # the same field, not a copy that could drift
        assert Verdict.model_fields[name].annotation == Evaluation.model_fields[name].annotation


def test_the_report_is_an_evaluation_and_builds_every_field() -> None:
    assert issubclass(Report, Evaluation)
    assert list(Report.model_fields) == list(Evaluation.model_fields)
    report = Report(
        unit=("source", "target"), unit_exception="why", scheme_exception="because", ci_level=0.9
    )
    report.metric = MetricValue(name="spearman", value=0.5)
    report.baselines = (BaselineResult(name="b", value=0.25),)
    report.strongest_baseline = "b"
    report.estimate = np.float64(0.25)
    report.ci = (np.float64(0.125), 0.375)
    report.p_boot = np.float64(0.0625)
    report.decision_p = DecisionP(p=0.0625, test="bootstrap")
    report.n_units, report.n_rows, report.n_clusters = np.int64(8), 16, np.int64(4)
    report.bootstrap = BootstrapReport(scheme="iid", keys=(), n_boot=100, seed=0, interval="bca")
    report.tests["t"] = {"p": np.float64(0.5), "values": np.array([1.0, math.nan])}
    report.power = PowerReport(mde=0.5, note="n")
    report.warnings = ("bootstrap: a warning",)
    built = report.build("pass", "because")
    assert type(built) is Evaluation
    unset = [
        name for name, info in Evaluation.model_fields.items() if getattr(built, name) == info.default
    ]
    # every field of the report reached the evaluation, but the look's rule, which the
    # service sets after the claim's own evaluation (verdicts.sequential)
    assert unset == ["sequential"]
    assert built.model_dump(mode="json") == {
        "verdict": "pass",
        "reason": "because",
        "metric": {"name": "spearman", "value": 0.5},
        "baselines": [
            {"name": "b", "value": 0.25, "note": None, "gap": None, "gap_ci": None, "cv": None}
        ],
        "strongest_baseline": "b",
        "estimate": 0.25,
        "ci": [0.125, 0.375],
        "ci_level": 0.9,
        "p_boot": 0.0625,
        "decision_p": {"p": 0.0625, "test": "bootstrap"},
        "n_units": 8,
        "n_rows": 16,
        "n_clusters": 4,
        "unit": ["source", "target"],
        "unit_exception": "why",
        "scheme_exception": "because",
        "bootstrap": {
            "scheme": "iid",
            "keys": [],
            "n_boot": 100,
            "seed": 0,
            "interval": "bca",
            "chosen_by": None,
            "design": None,
        },
        "tests": {"t": {"p": 0.5, "values": [1.0, None]}},
        "power": {"mde": 0.5, "power": 0.8, "note": "n", "standard_error": None},
        "warnings": ["bootstrap: a warning"],
    }
    assert type(built.estimate) is float and type(built.n_units) is int


def test_an_interval_with_an_undefined_end_is_none() -> None:
    report = Report(unit=("u",), unit_exception=None, ci_level=0.95)
    report.ci = (0.1, math.nan)
    assert report.build("inconclusive", "r").ci is None


def test_the_service_verdict_takes_every_evaluated_field() -> None:
    evaluation = Evaluation(
        verdict="fail",
        reason="r",
        metric=MetricValue(name="m", value=1.0),
        baselines=(BaselineResult(name="b", value=None, note="n"),),
        n_units=3,
        unit=("u",),
        tests={"x": {"p": 0.5}},
    )
    spec = claim(kind="contrast", experiment="e", measures=["a", "b"], expect="fail")
    verdict = make_verdict(
        spec, evaluation, version=2, spec_hash="h", data_hash="d", preregistered=True
    )
    assert verdict.model_dump(include=set(Evaluation.model_fields)) == evaluation.model_dump()
    assert (verdict.claim, verdict.claim_version, verdict.kind, verdict.expect) == (
        "c",
        2,
        "contrast",
        "fail",
    )
    assert (verdict.spec_hash, verdict.data_hash, verdict.preregistered) == ("h", "d", True)
