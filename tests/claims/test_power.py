"""The minimum detectable effect of the claim's own design (`claims.power.design_power`)."""

from __future__ import annotations

import math

import pytest

from gate_service.claims import evaluate_claim
from gate_service.claims.power import design_power
from producers.synthetic import PAIRWISE
from producers.synthetic.models import PairwiseConfig
from schemas.verdicts import BootstrapReport, Evaluation
from tests.claims.datasets import SPECS, claim, from_rows, pairwise

Z_975 = 1.959963984540054
Z_80 = 0.8416212335729143
T_975_5, T_80_5 = 2.570582, 0.919544  # Student quantiles, 5 df (tables)


def _evaluation(**fields: object) -> Evaluation:
    base: dict[str, object] = {"verdict": "fail", "reason": "r", "n_units": 6}
    return Evaluation.model_validate({**base, **fields})


def _iid() -> BootstrapReport:
    return BootstrapReport(scheme="iid", keys=(), n_boot=1000, seed=0, interval="percentile")


def test_a_tiny_iid_contrast_by_hand() -> None:
    spec = claim(kind="contrast", experiment="samebody", measures=["gain_same", "gain_cross"])
    evaluation = _evaluation(
        bootstrap=_iid(),
        tests={
            "bootstrap": {"standard_error": 0.1},
            "sign_flip": {"p": 0.03125, "exact": True, "min_attainable_p": 0.03125},
        },
    )
    power = design_power(spec, evaluation)
    assert power is not None and power.mde == pytest.approx((T_975_5 + T_80_5) * 0.1, abs=1e-6)
    assert power.standard_error == 0.1 and power.power == 0.8
    assert power.note.startswith("an effect smaller than 0.349 could not be detected with 6 pairs")
    assert "(t_0.975 + t_0.8) (5 df) x 0.1" in power.note


def test_an_iid_association_by_hand_on_fishers_scale() -> None:
    spec = claim(
        kind="association",
        experiment=PAIRWISE,
        outcome="transfer_gain",
        x={"covariate": "distance"},
    )
    evaluation = _evaluation(
        n_units=30, estimate=0.5, bootstrap=_iid(), tests={"bootstrap": {"standard_error": 0.1}}
    )
    power = design_power(spec, evaluation)
    # tanh((z_0.975 + z_0.8) * 0.1 / (1 - 0.5^2))
    assert power is not None and power.mde == pytest.approx(0.357088323356636, abs=1e-12)
    assert power.mde == pytest.approx(math.tanh((Z_975 + Z_80) * 0.1 / 0.75), abs=1e-14)
    # a cluster scheme of 10 clusters: Student quantiles with 9 df
    clustered = evaluation.model_copy(
        update={
            "n_clusters": 10,
            "bootstrap": BootstrapReport(
                scheme="cluster", keys=("target",), n_boot=1000, seed=0, interval="percentile"
            ),
        }
    )
    wider = design_power(spec, clustered)
    assert wider is not None and wider.mde == pytest.approx(0.3964317015794665, abs=1e-12)
    assert "with 30 units (10 clusters) under the cluster bootstrap over target" in wider.note


def test_crossed_mde_exceeds_iid_mde_on_the_same_data() -> None:
    data = pairwise(PairwiseConfig(n_bodies=10, seeds=1, source_sd=0.8, distance_slope=-0.3))
    common = dict(
        kind="association",
        experiment=PAIRWISE,
        outcome="transfer_gain",
        x={"covariate": "distance"},
        direction="negative",
        n_boot=1000,
    )
    exception = "the test compares schemes on the same pairs"
    iid = evaluate_claim(
        claim(**common, bootstrap={"scheme": "iid"}, scheme_exception=exception), data
    )
    crossed = evaluate_claim(
        claim(
            **common,
            bootstrap={"scheme": "crossed", "keys": ["source", "target"]},
            scheme_exception=exception,
        ),
        data,
    )
    assert iid.estimate == crossed.estimate and iid.n_units == crossed.n_units == 90
    assert iid.power is not None and crossed.power is not None
    assert iid.power.mde is not None and crossed.power.mde is not None
    assert crossed.power.mde > 1.3 * iid.power.mde
    assert "under the crossed bootstrap over source x target" in crossed.power.note
    # the iid mde is close to the iid Fisher-z formula (Spearman's spread is a little wider)
    fisher = math.tanh((Z_975 + Z_80) / math.sqrt(90 - 3))
    assert fisher * 0.85 < iid.power.mde < fisher * 1.25


def test_no_effect_is_detectable_with_4_pairs() -> None:
    rows = [
        ({"seed": str(i)}, None, {"gain_same": 1.0 + d, "gain_cross": 1.0}, {})
        for i, d in enumerate([0.1, 0.3, 0.2, 0.4])
    ]
    spec = claim(
        kind="contrast",
        experiment="synthetic.samebody.v1",
        measures=["gain_same", "gain_cross"],
        direction="greater",
        n_boot=1000,
    )
    evaluation = evaluate_claim(spec, from_rows(SPECS["synthetic.samebody.v1"], rows))
    assert evaluation.verdict == "fail"  # the interval excludes 0, the sign-flip cannot
    assert evaluation.power is not None and evaluation.power.mde is None
    assert evaluation.power.note == (
        "an effect of any size could not be detected with 4 pairs: the smallest attainable "
        "sign-flip p is 0.125 (>= alpha = 0.05)"
    )


def test_overdispersion_reports_a_variance_ratio_and_components_none() -> None:
    spec = claim(
        kind="overdispersion", experiment=PAIRWISE, outcome="success_transfer", group_by="target"
    )
    evaluation = _evaluation(n_units=40, tests={"overdispersion": {"df": 10, "p": 0.3}})
    power = design_power(spec, evaluation)
    assert power is not None and power.mde == pytest.approx(18.307038 / 6.179079, abs=1e-6)
    assert power.note.startswith("a variance ratio below 2.96 could not be detected with 10 df")
    components = claim(
        kind="variance_components",
        experiment=PAIRWISE,
        outcome="transfer_gain",
        factors=["target", "source"],
    )
    assert design_power(components, _evaluation(verdict="descriptive")) is None


def test_without_a_standard_error_there_is_no_mde() -> None:
    spec = claim(
        kind="association",
        experiment=PAIRWISE,
        outcome="transfer_gain",
        x={"covariate": "distance"},
    )
    power = design_power(spec, _evaluation(verdict="inconclusive", n_units=3))
    assert power is not None and power.mde is None
    assert power.note == (
        "no minimum detectable effect: no standard error of the correlation at n = 3 units "
        "(the interval was not computed)"
    )
