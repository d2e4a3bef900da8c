"""`best_of`: the best of m model predictors, decided at the Bonferroni level 1 - alpha/m."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from gate_service.claims import ClaimRefused, evaluate_claim, validate_against_experiment
from gate_service.claims.predictors import model_predictions
from producers.synthetic import BODY_KIND
from schemas.claims import ModelPredictor
from tests.claims.datasets import ORACLE, claim, from_rows

FEATURES = [f"f{i}" for i in range(6)]
SETS = {
    "all": "target",
    "first_three": ["heldout.f0", "heldout.f1", "heldout.f2"],
    "last_three": ["heldout.f3", "heldout.f4", "heldout.f5"],
    "one": ["heldout.f0"],
}


def _bodies(n: int, slope: float, seed: int):
    """n held-out bodies with six random features; gain = slope * f0 + noise."""
    rng = np.random.default_rng(seed)
    features = rng.normal(size=(n, len(FEATURES)))
    gain = slope * features[:, 0] + rng.normal(0.0, 1.0, size=n)
    rows = [
        ({"heldout": f"b{i:02d}"}, 0,
         {"gain": float(gain[i]), "success_scratch": 0.5, "n_eval": 50}, {"fold": "f0"})
        for i in range(n)
    ]
    entities = {
        BODY_KIND: {
            f"b{i:02d}": {"class": "arm", "features": dict(zip(FEATURES, map(float, row),
                                                                strict=True))}
            for i, row in enumerate(features)
        }
    }
    return from_rows(ORACLE, rows, entities)


def _candidates(models=("ridge", "knn"), sets=SETS):
    return [
        {"model": model, "features": features, "cv": "leave_one_unit_out",
         "label": f"{model}-{name}".replace("_", "-")}
        for model in models
        for name, features in sets.items()
    ]


def _best_of(**fields):
    base = dict(kind="best_of", experiment=ORACLE.name, outcome="gain",
                candidates=_candidates(), direction="positive", n_boot=1000)
    return claim(**{**base, **fields})


def test_planted_signal_passes_and_reports_every_candidate() -> None:
    data = _bodies(30, 1.5, 0)
    evaluation = evaluate_claim(_best_of(), data)
    assert evaluation.verdict == "pass", evaluation.reason
    selection = evaluation.tests["selection"]
    assert selection["m"] == 8 and len(selection["candidates"]) == 8
    values = {c["label"]: c["metric"] for c in selection["candidates"]}
    assert selection["selected"] == max(values, key=values.__getitem__)
    assert evaluation.estimate == pytest.approx(max(values.values()))
    # the selected candidate's metric is the Spearman of its own held-out predictions
    spec = _best_of()
    chosen = next(c for c in spec.candidates if c.label == selection["selected"])
    units = data.table.units
    y = np.array([u.measures["gain"] for u in units])
    from gate_service.claims.frame import build_frame

    frame = build_frame(spec, data)
    predictions = model_predictions(
        ModelPredictor(model=chosen.model, features=chosen.features, cv=chosen.cv),
        frame, data, y, 0, source=None, target="heldout",
    )
    assert evaluation.estimate == pytest.approx(stats.spearmanr(predictions, y).statistic)
    assert evaluation.reason.startswith(f"best of 8 candidates: {selection['selected']} spearman")
    assert "Bonferroni 99.375% CI" in evaluation.reason


def test_the_bonferroni_level_by_hand() -> None:
    # alpha 0.05 over 8 candidates: each at 0.05 / 8 = 0.00625, a 99.375% interval
    evaluation = evaluate_claim(_best_of(), _bodies(30, 1.5, 0))
    selection = evaluation.tests["selection"]
    assert evaluation.ci_level == pytest.approx(0.99375)
    assert selection["level"] == pytest.approx(0.99375)
    assert selection["unadjusted_level"] == pytest.approx(0.95)
    assert "NOT selection-adjusted" in selection["unadjusted_note"]
    # the adjusted interval contains the unadjusted one (same draws, wider level)
    (lo, hi), (ulo, uhi) = evaluation.ci, selection["unadjusted_ci"]
    assert lo <= ulo and hi >= uhi
    assert selection["ci"] == [lo, hi]
    assert evaluation.p_boot == pytest.approx(min(1.0, 8 * selection["p_selected"]))
    # three candidates at alpha 0.06: 0.02 each, a 98% interval
    three = evaluate_claim(
        _best_of(alpha=0.06, candidates=_candidates(("ridge",), dict(list(SETS.items())[:3]))),
        _bodies(30, 1.5, 0),
    )
    assert three.tests["selection"]["m"] == 3
    assert three.ci_level == pytest.approx(0.98)
    assert "Bonferroni 98% CI" in three.reason


def test_the_decision_is_the_adjusted_interval_not_the_plain_one() -> None:
    # find a dataset whose unadjusted interval excludes 0 but the Bonferroni one does not
    for seed in range(40):
        evaluation = evaluate_claim(_best_of(n_boot=500), _bodies(20, 0.0, seed))
        selection = evaluation.tests["selection"]
        if selection["unadjusted_ci"][0] > 0 and evaluation.ci[0] <= 0:
            assert evaluation.verdict == "fail", evaluation.reason
            return
    pytest.fail("no null dataset where selection alone made the plain interval exclude 0")


def test_null_with_many_candidates_fails_at_about_the_nominal_rate_or_below() -> None:
    # 60 pure-noise datasets, 8 candidates each: the best of them tested at 95% would
    # "pass" far more often than 2.5% (one-sided); Bonferroni keeps it at or below
    adjusted = plain = 0
    for seed in range(60):
        evaluation = evaluate_claim(_best_of(n_boot=400), _bodies(20, 0.0, 100 + seed))
        adjusted += evaluation.verdict == "pass"
        plain += evaluation.tests["selection"]["unadjusted_ci"][0] > 0
    # binomial(60, 0.025): P(X >= 5) = 0.018; the plain rule exceeds the adjusted one
    assert adjusted <= 4, adjusted
    assert plain > adjusted, (plain, adjusted)


def test_direction_negative_selects_the_most_negative() -> None:
    # a fitted model orients itself, so a real signal shows as a positive correlation of
    # its held-out predictions: claiming a negative one selects the lowest and fails
    data = _bodies(30, 1.5, 0)
    evaluation = evaluate_claim(_best_of(direction="negative"), data)
    values = {c["label"]: c["metric"] for c in evaluation.tests["selection"]["candidates"]}
    assert evaluation.estimate == pytest.approx(min(values.values()))
    assert evaluation.tests["selection"]["selected"] == min(values, key=values.__getitem__)
    assert evaluation.verdict == "fail", evaluation.reason
    assert evaluation.reason.endswith("does not lie wholly below 0")


def test_deterministic() -> None:
    data = _bodies(20, 1.0, 3)
    first, second = evaluate_claim(_best_of(), data), evaluate_claim(_best_of(), data)
    assert first == second


@pytest.mark.parametrize(
    ("candidates", "message"),
    [
        ([{"model": "ridge", "features": ["heldout.nope"]}, {"model": "knn"}],
         r"candidates\[1\].features: 'pair_difference' needs an entity-mapped roles\.source"),
        ([{"model": "ridge", "features": "target"}, {"model": "ridge", "features": "target"}],
         r"candidates: labels repeat \(\['ridge:target'\]\)"),
        ([{"model": "ridge", "features": ["nope"]}, {"model": "knn", "features": "target"}],
         r"candidates\[0\].features: 'nope' is neither a covariate"),
    ],
)
def test_refusals_name_the_candidate(candidates, message: str) -> None:
    with pytest.raises(ClaimRefused, match=message):
        validate_against_experiment(_best_of(candidates=candidates), ORACLE)


def test_needs_two_candidates() -> None:
    with pytest.raises(ValueError, match="at least 2 items"):
        _best_of(candidates=_candidates()[:1])
