"""Association with `residualize` and the `shared` bootstrap scheme, end to end in the evaluator."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import statsmodels.formula.api as smf
from scipy import stats

from gate_service.claims import ClaimRefused, evaluate_claim, validate_against_experiment
from gate_service.stats import draw_weights, make_scheme, weighted_spearman
from producers.synthetic import PAIRWISE
from producers.synthetic.models import PairwiseConfig
from tests.claims.datasets import SPECS, distance_law, distance_world, pairwise

SHARED = {"scheme": "shared", "keys": ["source", "target"]}


def _columns(data):
    units = data.table.units
    return pd.DataFrame(
        {
            "y": [u.measures["transfer_gain"] for u in units],
            "distance": [u.covariates["distance"] for u in units],
            "source": [u.unit["source"] for u in units],
            "target": [u.unit["target"] for u in units],
        }
    )


def test_residualized_estimate_is_spearman_with_statsmodels_residuals() -> None:
    data = distance_world(-0.8)
    evaluation = evaluate_claim(distance_law(residualize=["target", "source"]), data)
    frame = _columns(data)
    residual = smf.ols("y ~ C(target) + C(source)", data=frame).fit().resid
    expected = stats.spearmanr(frame["distance"], residual).statistic
    assert evaluation.estimate == pytest.approx(expected, abs=1e-12)
    entry = evaluation.tests["residualize"]
    assert entry["keys"] == ["target", "source"] and entry["held_fixed"] is True
    assert "held fixed under the bootstrap" in entry["note"]
    assert entry["n_parameters"] == 1 + 7 + 7
    assert evaluation.reason.startswith("spearman(distance, residual transfer_gain)")
    assert evaluation.verdict == "pass", evaluation.reason


def test_a_target_level_x_has_zero_pearson_with_the_residual() -> None:
    # the residual is orthogonal to the target indicators, so any x constant within a
    # target (its scratch success) has Pearson exactly 0 with it, however strong raw
    data = distance_world(0.0, target_sd=1.0)
    fields = dict(x={"measure": "success_scratch"}, direction="nonzero", metric="pearson")
    raw = evaluate_claim(distance_law(**fields), data)
    resid = evaluate_claim(distance_law(**fields, residualize=["target", "source"]), data)
    assert raw.estimate is not None and abs(raw.estimate) > 0.1
    assert resid.estimate == pytest.approx(0.0, abs=1e-10)
    assert resid.verdict == "fail", resid.reason


def test_residuals_are_held_fixed_under_the_bootstrap() -> None:
    # the bootstrap distribution is the weighted Spearman of x with the fixed residuals
    data = distance_world(-0.8)
    spec = distance_law(residualize=["target", "source"], n_boot=200, bootstrap=SHARED)
    evaluation = evaluate_claim(spec, data)
    frame = _columns(data)
    residual = smf.ols("y ~ C(target) + C(source)", data=frame).fit().resid.to_numpy()
    bodies = sorted(set(frame["source"]) | set(frame["target"]))
    code = {b: i for i, b in enumerate(bodies)}
    scheme = make_scheme(
        "shared",
        [
            np.array([code[s] for s in frame["source"]]),
            np.array([code[t] for t in frame["target"]]),
        ],
    )
    weights = draw_weights(scheme, n_boot=200, rng=np.random.default_rng(0))
    draws = weighted_spearman(frame["distance"].to_numpy(), residual, weights).values
    low, high = np.nanquantile(draws, [0.025, 0.975])
    assert evaluation.ci == pytest.approx((low, high), abs=1e-12)


def test_shared_scheme_on_an_association() -> None:
    data = distance_world(-0.8)
    evaluation = evaluate_claim(distance_law(bootstrap=SHARED), data)
    assert evaluation.verdict == "pass", evaluation.reason
    assert evaluation.n_clusters == 8  # the bodies, shared by source and target
    assert evaluation.bootstrap is not None and evaluation.bootstrap.scheme == "shared"
    again = evaluate_claim(distance_law(bootstrap=SHARED), data)
    assert again.ci == evaluation.ci  # deterministic
    crossed = evaluate_claim(distance_law(), data)
    assert crossed.ci != evaluation.ci


def test_shared_with_too_few_levels_is_inconclusive() -> None:
    data = pairwise(PairwiseConfig(n_bodies=4, seeds=1, distance_slope=-0.8))
    evaluation = evaluate_claim(distance_law(bootstrap=SHARED), data)
    assert evaluation.verdict == "inconclusive"
    assert "4 levels shared by 'source' and 'target'" in evaluation.reason


@pytest.mark.parametrize(
    ("residualize", "message"),
    [
        (["target", "target"], "residualize: the two keys are the same"),
        (["target", "distance"], "residualize: covariate 'distance' is real, not a factor"),
        (["target", "nobody"], "residualize: 'nobody' is not a unit key or covariate"),
    ],
)
def test_residualize_refusals(residualize: list[str], message: str) -> None:
    with pytest.raises(ClaimRefused, match=message):
        validate_against_experiment(distance_law(residualize=residualize), SPECS[PAIRWISE])


def test_shared_needs_two_keys() -> None:
    with pytest.raises(
        ValueError, match=r"scheme 'shared' needs exactly 2 key\(s\), got \['source'\]"
    ):
        distance_law(bootstrap={"scheme": "shared", "keys": ["source"]})
