"""Flatness: rising curves pass, flat ceilings fail, degenerate curves are explained."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from gate_service.claims import evaluate_claim
from producers.synthetic import DIVERSITY, DIVERSITY_UNCONTROLLED
from producers.synthetic.models import DiversityConfig
from schemas import ExperimentSpec
from tests.claims.datasets import claim, diversity, from_rows

CURVES = ExperimentSpec.model_validate(
    {"name": "curves.v1", "unit_keys": ["curve", "x"], "measures": {"y": {"type": "real"}}}
)
XS = (1, 2, 3, 6)


def _curves(ys: dict[str, list[float]]):
    rows = [
        ({"curve": name, "x": str(x)}, None, {"y": y}, {})
        for name, values in ys.items()
        for x, y in zip(XS, values, strict=True)
    ]
    return from_rows(CURVES, rows)


def _spec(**fields):
    base = dict(
        kind="flatness", experiment="curves.v1", outcome="y", x="x", curve_by="curve", n_boot=1000
    )
    return claim(**{**base, **fields})


def test_rising_curves_pass() -> None:
    ys = {f"c{i}": [0.1 * x + 0.01 * i for x in XS] for i in range(5)}
    ys["c5"] = [0.1, 0.3, 0.2, 0.5]
    evaluation = evaluate_claim(_spec(), _curves(ys))
    assert evaluation.verdict == "pass", evaluation.reason
    flat = evaluation.tests["flatness"]
    assert (flat["n_curves"], flat["n_flat"], flat["fraction_flat"]) == (6, 0, 0.0)
    c5 = flat["per_curve"][5]
    assert c5["spearman"] == pytest.approx(stats.spearmanr(XS, [0.1, 0.3, 0.2, 0.5]).statistic)
    assert c5["range"] == pytest.approx(0.4)
    assert evaluation.estimate == pytest.approx((5 + c5["spearman"]) / 6)
    assert (evaluation.n_units, evaluation.n_rows) == (6, 24)
    assert evaluation.reason.startswith("0 of 6 curves flat (range < 0.06; allowance 0.333)")


def test_too_many_flat_curves_fail() -> None:
    ys = {f"r{i}": [0.1 * x for x in XS] for i in range(3)}
    ys |= {f"f{i}": [0.50, 0.51, 0.52, 0.53] for i in range(3)}
    evaluation = evaluate_claim(_spec(), _curves(ys))
    assert evaluation.tests["flatness"]["n_flat"] == 3
    assert evaluation.verdict == "fail"
    assert (
        "3 of 6 curves flat" in evaluation.reason and "exceeds the allowance" in evaluation.reason
    )
    # the same curves pass with a generous allowance
    assert evaluate_claim(_spec(allowance=0.5), _curves(ys)).verdict == "pass"


def test_constant_curve_counts_as_zero_spearman() -> None:
    ys = {f"r{i}": [0.1 * x for x in XS] for i in range(5)}
    ys["const"] = [0.4, 0.4, 0.4, 0.4]
    evaluation = evaluate_claim(_spec(), _curves(ys))
    entry = next(c for c in evaluation.tests["flatness"]["per_curve"] if c["curve"] == "const")
    assert entry["spearman"] == 0.0 and entry["flat"] is True
    assert "constant curve" in entry["note"]
    assert evaluation.estimate == pytest.approx(5 / 6)


def test_curves_without_a_common_direction_fail() -> None:
    rng = np.random.default_rng(3)
    ys = {f"n{i}": sorted(rng.uniform(0.0, 1.0, 4), reverse=i % 2 == 1) for i in range(8)}
    evaluation = evaluate_claim(_spec(), _curves(ys))
    assert evaluation.estimate == pytest.approx(0.0)
    assert evaluation.verdict == "fail"
    assert "does not lie above 0" in evaluation.reason


def test_too_few_or_too_short_curves_are_inconclusive() -> None:
    ys = {f"r{i}": [0.1 * x for x in XS] for i in range(4)}
    few = evaluate_claim(_spec(), _curves(ys))
    assert few.verdict == "inconclusive"
    assert few.reason == "4 curves: a flatness claim needs at least 5"
    ys["r4"] = [0.1 * x for x in XS]
    short = evaluate_claim(_spec(where={"x": [1, 2]}), _curves(ys))
    assert short.verdict == "inconclusive"
    assert "every curve needs at least 3" in short.reason


def test_diversity_curve_is_volume_not_a_law_once_volume_is_fixed() -> None:
    uncontrolled = evaluate_claim(
        _spec(
            experiment=DIVERSITY_UNCONTROLLED, outcome="success_fewshot", x="k", curve_by="heldout"
        ),
        diversity(DiversityConfig(volume_controlled=False, volume_effect=0.8)),
    )
    assert uncontrolled.verdict == "pass", uncontrolled.reason
    controlled = evaluate_claim(
        _spec(experiment=DIVERSITY, outcome="success_fewshot", x="k", curve_by="heldout"),
        diversity(DiversityConfig(seeds=3)),
    )
    assert controlled.verdict == "fail", controlled.reason


def test_few_curves_report_the_t_interval_of_the_mean_spearman() -> None:
    ys = {f"c{i}": [0.1 * x + 0.01 * i for x in XS] for i in range(4)}
    ys["d0"] = [0.1, 0.3, 0.2, 0.5]
    ys["d1"] = [0.5, 0.3, 0.4, 0.6]
    evaluation = evaluate_claim(_spec(), _curves(ys))
    rho = [c["spearman"] for c in evaluation.tests["flatness"]["per_curve"]]
    low, high = stats.t.interval(0.95, 5, loc=np.mean(rho), scale=stats.sem(rho))
    assert evaluation.ci == pytest.approx((low, min(high, 1.0)), rel=1e-12)
    assert evaluation.bootstrap is not None and evaluation.bootstrap.interval == "t"
    assert evaluation.tests["bootstrap"]["df"] == 5


def test_the_t_interval_is_clipped_to_the_range_of_a_spearman() -> None:
    ys = {f"c{i}": [0.1 * x + 0.01 * i for x in XS] for i in range(5)}
    ys["d0"] = [0.1, 0.3, 0.2, 0.5]
    evaluation = evaluate_claim(_spec(), _curves(ys))
    assert evaluation.ci is not None and evaluation.ci[1] == 1.0
    assert evaluation.verdict == "pass"
