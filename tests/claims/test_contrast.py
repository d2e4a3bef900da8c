"""Contrasts: hand-computed cases, planted effects, the volume guard."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from gate_service.claims import ClaimRefused, evaluate_claim
from producers.synthetic import DIVERSITY, DIVERSITY_UNCONTROLLED, SAMEBODY
from producers.synthetic.models import DiversityConfig, SameBodyConfig
from tests.claims.datasets import SPECS, claim, diversity, from_rows, samebody

N_BOOT = 1000


def _seeds(differences: list[float]):
    rows = [
        ({"seed": str(i)}, None, {"gain_same": 1.0 + d, "gain_cross": 1.0}, {})
        for i, d in enumerate(differences)
    ]
    return from_rows(SPECS[SAMEBODY], rows)


def _same_body(**fields):
    fields.setdefault("direction", "greater")
    return claim(
        kind="contrast",
        experiment=SAMEBODY,
        measures=["gain_same", "gain_cross"],
        n_boot=N_BOOT,
        **fields,
    )


def test_five_known_differences() -> None:
    d = [0.1, 0.2, 0.3, 0.4, 0.5]
    evaluation = evaluate_claim(_same_body(), _seeds(d))
    assert evaluation.metric is not None and evaluation.metric.name == "mean_difference"
    assert evaluation.estimate == pytest.approx(0.3, abs=1e-12)
    reference = stats.ttest_1samp(d, 0.0)
    t = evaluation.tests["t"]
    assert t["statistic"] == pytest.approx(reference.statistic, rel=1e-9)
    assert t["p"] == pytest.approx(reference.pvalue, rel=1e-9)
    assert t["df"] == 4
    # all five positive: exact two-sided sign-flip p = 2 / 2^5, also the smallest attainable
    assert evaluation.tests["sign_flip"] == {"p": 2 / 32, "exact": True, "min_attainable_p": 2 / 32}
    # the interval excludes 0, but at n = 5 the exact test cannot reach p < 0.05
    assert evaluation.ci is not None and evaluation.ci[0] > 0
    assert evaluation.verdict == "fail"
    assert "sign-flip p = 0.062 >= 0.05" in evaluation.reason
    # and so no effect of any size is detectable at n = 5
    assert evaluation.power is not None and evaluation.power.mde is None
    assert "smallest attainable sign-flip p is 0.062" in evaluation.power.note
    assert (evaluation.n_units, evaluation.n_rows, evaluation.n_clusters) == (5, 5, None)


def test_six_positive_differences_pass() -> None:
    evaluation = evaluate_claim(_same_body(), _seeds([0.1, 0.2, 0.3, 0.4, 0.5, 0.25]))
    assert evaluation.tests["sign_flip"]["p"] == 2 / 64
    assert evaluation.verdict == "pass"
    assert evaluation.reason.startswith("mean paired difference +0.292, 95% CI [+")
    assert "excludes 0 and the exact sign-flip p = 0.031 < 0.05" in evaluation.reason


def test_wrong_direction_fails() -> None:
    evaluation = evaluate_claim(
        _same_body(direction="less"), _seeds([0.1, 0.2, 0.3, 0.4, 0.5, 0.2])
    )
    assert evaluation.verdict == "fail"
    assert "lies above 0, not below as claimed" in evaluation.reason


def test_planted_same_body_passes_and_null_fails() -> None:
    planted = evaluate_claim(_same_body(), samebody(SameBodyConfig()))
    assert planted.verdict == "pass", planted.reason
    assert planted.n_units == 10
    null = evaluate_claim(_same_body(), samebody(SameBodyConfig(same_effect=0.0)))
    assert null.verdict == "fail", null.reason


def _diversity_claim(experiment: str = DIVERSITY, **fields):
    base = dict(
        kind="contrast",
        experiment=experiment,
        outcome="success_fewshot",
        factor="k",
        levels=[6, 1],
        paired_by=["heldout"],
        direction="greater",
        volume_control={"budget": "total_episodes"},
        n_boot=N_BOOT,
    )
    return claim(**{**base, **fields})


def test_diversity_at_fixed_budget_planted_passes_and_null_fails() -> None:
    planted = evaluate_claim(_diversity_claim(), diversity(DiversityConfig(diversity_effect=0.6)))
    assert planted.verdict == "pass", planted.reason
    assert (planted.n_units, planted.n_rows) == (7, 42)
    assert planted.tests["volume_control"] == {
        "budget": "total_episodes",
        "equal": True,
        "n_pairs": 7,
    }
    assert planted.tests["pairs"]["levels"] == ["6", "1"]
    null = evaluate_claim(_diversity_claim(), diversity(DiversityConfig()))
    assert null.verdict == "fail", null.reason


def test_unequal_budgets_are_refused_as_volume_confounded() -> None:
    data = diversity(DiversityConfig(volume_controlled=False))
    with pytest.raises(
        ClaimRefused,
        match=r"^volume_control\.budget: 'total_episodes' differs "
        r"between k = 6 and k = 1 in 7 of 7 pairs \(h0: \[360\.0\] vs \[60\.0\]",
    ):
        evaluate_claim(_diversity_claim(DIVERSITY_UNCONTROLLED), data)


def test_levels_match_unit_key_text_and_missing_levels_drop_pairs() -> None:
    data = diversity(DiversityConfig(diversity_effect=0.6))
    by_text = evaluate_claim(_diversity_claim(levels=["6", "1"]), data)
    assert by_text.estimate == evaluate_claim(_diversity_claim(), data).estimate
    dropped = evaluate_claim(_diversity_claim(where={"k": [1, 6], "heldout": ["h0", "h1"]}), data)
    assert dropped.tests["pairs"]["n_pairs"] == 2
    assert dropped.verdict == "inconclusive"
    assert dropped.reason == "2 independent units: a paired contrast needs at least 3"


def test_too_few_clusters_is_inconclusive_with_the_count_needed() -> None:
    evaluation = evaluate_claim(
        _same_body(bootstrap={"scheme": "cluster", "keys": ["seed"]}), _seeds([0.1, 0.2, 0.3, 0.4])
    )
    assert evaluation.verdict == "inconclusive"
    assert "4 levels of 'seed': a cluster bootstrap needs at least 5 clusters per key" in (
        evaluation.reason
    )


def test_degenerate_differences_are_inconclusive() -> None:
    constant = evaluate_claim(_same_body(), _seeds([0.25] * 6))
    assert constant.verdict == "inconclusive"
    assert "zero variance" in constant.reason
    zeros = evaluate_claim(_same_body(), _seeds([0.0] * 6))
    assert zeros.verdict == "inconclusive"
    assert "all 6 paired differences are 0" in zeros.reason


def _exact(differences: list[float]):
    """Differences taken as given: gain_same = d, gain_cross = 0 (no rounding)."""
    rows = [
        ({"seed": str(i)}, None, {"gain_same": d, "gain_cross": 0.0}, {})
        for i, d in enumerate(differences)
    ]
    return from_rows(SPECS[SAMEBODY], rows)


def test_monte_carlo_sign_flip_above_twenty_passes_and_says_so() -> None:
    d = list(np.linspace(0.05, 0.3, 24))
    evaluation = evaluate_claim(_same_body(), _seeds(d))
    assert evaluation.tests["sign_flip"]["exact"] is False
    assert evaluation.verdict == "pass"
    assert evaluation.reason.endswith("excludes 0 and the Monte Carlo sign-flip p = 1.0e-04 < 0.05")


# 60 differences (the bootstrap percentile interval) whose interval lies above 0 but whose
# sign-flip p is 0.061 (on 100,000 Monte Carlo patterns; the t-test's p is 0.061)
BORDERLINE = [
    1.58, 0.62, -0.33, -1.09, -0.86, -0.72, -1.86, 1.47, 0.4, 0.84, -1.12, -0.19, 0.06, 0.38,
    0.09, -0.94, 1.39, 1.01, 0.37, 1.33, 1.51, 1.69, 0.46, -0.01, -0.18, 1.19, -0.4, -0.61,
    0.85, 0.82, 0.94, -0.55, 0.6, 1.22, -0.18, 0.03, 0.0, 1.82, 1.2, -1.04, -1.22, 0.95, 0.09,
    0.83, 0.57, 1.31, -1.33, -0.25, 0.55, 0.53, -0.65, -0.23, -0.29, 0.34, 1.0, 0.02, 0.15,
    -1.79, -0.76, 2.15,
]  # fmt: skip


def test_monte_carlo_sign_flip_gates_above_twenty() -> None:
    evaluation = evaluate_claim(_same_body(), _exact(BORDERLINE))
    assert evaluation.bootstrap is not None and evaluation.bootstrap.interval == "percentile"
    assert evaluation.ci is not None and evaluation.ci[0] > 0
    flip = evaluation.tests["sign_flip"]
    assert flip["exact"] is False and flip["p"] >= 0.05
    assert evaluation.verdict == "fail"
    assert "excludes 0, but the Monte Carlo sign-flip p = 0.064 >= 0.05 (10,000 sign " in (
        evaluation.reason
    )


@pytest.mark.parametrize("n", [3, 10, 59])
def test_below_sixty_pairs_the_interval_is_the_t_interval(n: int) -> None:
    d = list(np.random.default_rng(n).normal(0.2, 1.0, n))
    evaluation = evaluate_claim(_same_body(), _exact(d))
    low, high = stats.t.interval(0.95, n - 1, loc=np.mean(d), scale=stats.sem(d))
    assert evaluation.ci == pytest.approx((low, high), rel=1e-12)
    assert evaluation.bootstrap is not None and evaluation.bootstrap.interval == "t"
    assert evaluation.tests["bootstrap"]["interval"] == "t"
    assert evaluation.tests["bootstrap"]["df"] == n - 1
    assert evaluation.p_boot == pytest.approx(stats.ttest_1samp(d, 0.0).pvalue, rel=1e-9)


def test_from_sixty_pairs_the_interval_is_the_bootstraps() -> None:
    d = list(np.random.default_rng(60).normal(0.2, 1.0, 60))
    evaluation = evaluate_claim(_same_body(), _exact(d))
    assert evaluation.bootstrap is not None and evaluation.bootstrap.interval == "percentile"
    assert evaluation.tests["bootstrap"]["df"] is None
    t_low, _ = stats.t.interval(0.95, 59, loc=np.mean(d), scale=stats.sem(d))
    assert evaluation.ci is not None and evaluation.ci[0] != pytest.approx(t_low, rel=1e-6)
    bca = evaluate_claim(_same_body(bootstrap={"interval": "bca"}), _exact(d))
    assert bca.bootstrap is not None and bca.bootstrap.interval == "bca"


def test_a_cluster_scheme_reports_the_cluster_t_interval() -> None:
    d = [0.3, 0.1, 0.5, 0.2, 0.4, 0.35, 0.15, 0.25, 0.45, 0.05, 0.3, 0.2, 0.1, 0.4]
    evaluation = evaluate_claim(
        _same_body(bootstrap={"scheme": "cluster", "keys": ["seed"]}), _exact(d)
    )
    assert evaluation.bootstrap is not None and evaluation.bootstrap.interval == "cluster_t"
    entry = evaluation.tests["bootstrap"]
    g = 14  # one unit per level: the cluster bootstrap is the iid one
    se = entry["standard_error"] * np.sqrt(g / (g - 1))
    assert entry["df"] == g - 1 and entry["cluster_t"]["standard_error"] == pytest.approx(se)
    low, high = stats.t.interval(0.95, g - 1, loc=np.mean(d), scale=se)
    assert evaluation.ci == pytest.approx((low, high), rel=1e-12)
    assert evaluation.warnings == ()


@pytest.mark.parametrize(
    "differences",
    [
        [0.05] * 10,  # sd exactly 0
        [0.05000000000000002] * 10,  # the mean rounds: sd about 1e-17
        [0.05, 0.05000000000000001] * 5,  # one ulp apart: sd about 4e-18
    ],
)
def test_zero_variance_is_relative_to_the_size_of_the_differences(
    differences: list[float],
) -> None:
    evaluation = evaluate_claim(_same_body(), _exact(differences))
    assert evaluation.verdict == "inconclusive"
    assert "the 10 paired differences have zero variance (all +0.050)" in evaluation.reason


def test_small_differences_with_real_spread_are_not_zero_variance() -> None:
    d = [1e-12 * (1.0 + 0.1 * i) for i in range(10)]
    evaluation = evaluate_claim(_same_body(), _exact(d))
    assert evaluation.verdict == "pass", evaluation.reason


@pytest.mark.parametrize(
    ("differences", "ending"),
    [
        ([0.3, -0.1, 0.2], "includes 0"),  # interval spans 0
        ([-0.3, -0.2, -0.25], "lies below 0, not above as claimed"),  # the wrong side
    ],
)
def test_three_pairs_say_that_no_contrast_can_pass(differences: list[float], ending: str) -> None:
    # n = 3: the smallest two-sided exact sign-flip p is 2 / 2^3 = 0.25, above any alpha
    evaluation = evaluate_claim(_same_body(), _seeds(differences))
    assert evaluation.verdict == "fail"
    assert evaluation.tests["sign_flip"]["min_attainable_p"] == 0.25
    assert evaluation.reason.endswith(
        f"{ending}; no contrast of 3 pairs can pass: the smallest attainable exact sign-flip "
        "p is 0.25 >= 0.05"
    ), evaluation.reason


def test_at_six_pairs_nothing_is_said_about_the_attainable_p() -> None:
    evaluation = evaluate_claim(_same_body(), _seeds([0.3, -0.1, 0.2, -0.2, 0.1, 0.05]))
    assert evaluation.reason.endswith("includes 0"), evaluation.reason


def test_a_skewed_mean_of_few_pairs_is_inconclusive_with_its_skewness() -> None:
    from calibration.contrasts import PAIRED, paired_data
    from gate_service.claims.contrast import skew_limit

    d = np.array([-1.0, -0.9, -0.95, -1.0, -0.92, -0.98, -0.91, -1.0, -0.97, -0.5])
    spec = claim(
        kind="contrast", experiment=PAIRED.name, measures=["a", "b"], direction="less",
        n_boot=200,
    )
    evaluation = evaluate_claim(spec, paired_data(d))
    g1 = stats.skew(d, bias=False)
    assert evaluation.verdict == "inconclusive"
    assert f"sample skewness {g1:+.2f}, beyond 0.30 at n = 10" in evaluation.reason
    # right skew makes a claim of a positive mean conservative: not refused for it
    shifted = d + 2.0  # the same right skew, all positive
    greater = evaluate_claim(spec.model_copy(update={"direction": "greater"}), paired_data(shifted))
    assert greater.verdict == "pass"
    assert evaluation.tests["skewness"]["g1"] == pytest.approx(g1)
    assert evaluation.ci is not None and evaluation.ci[1] < 0.0  # it would have passed
    assert skew_limit(10) == pytest.approx(0.3) and skew_limit(20) == pytest.approx(
        0.3 * (13 / 3) ** 0.6
    )
    # a symmetric sample of the same size is decided as before
    sym = -np.array([0.9, 1.1, 1.0, 0.95, 1.05, 0.98, 1.02, 0.97, 1.03, 1.0])
    assert evaluate_claim(spec, paired_data(sym)).verdict == "pass"


# ---- estimand: median (issue 25 #4) ----------------------------------------------------


def _median_claim(direction: str = "greater", **fields):
    from calibration.contrasts import PAIRED

    return claim(
        kind="contrast",
        experiment=PAIRED.name,
        measures=["a", "b"],
        direction=direction,
        estimand="median",
        **fields,
    )


def _differences(values):
    from calibration.contrasts import paired_data

    return paired_data(np.asarray(values, dtype=float))


def test_a_median_contrast_by_hand() -> None:
    """Ten differences, eight positive: the order-statistic interval is d_(2) to d_(9),
    [-0.3, +2.5], and the sign test p = 112/1024: it fails; the same shifted up by 0.5
    has interval [+0.2, +3.0], nine of ten positive (p = 22/1024), and passes."""
    ten = [1.2, -0.3, 0.8, 2.5, 0.1, -1.1, 0.9, 1.7, 0.4, 3.0]
    failed = evaluate_claim(_median_claim(), _differences(ten))
    assert failed.verdict == "fail" and "includes 0" in failed.reason
    assert failed.ci == (-0.3, 2.5)
    assert failed.tests["sign_test"]["p"] == pytest.approx(112 / 1024)
    shifted = evaluate_claim(_median_claim(), _differences(np.add(ten, 0.5)))
    assert shifted.verdict == "pass", shifted.reason
    assert shifted.ci == pytest.approx((0.2, 3.0))
    assert shifted.estimate == pytest.approx(1.35)
    assert shifted.decision_p is not None and shifted.decision_p.test == "sign_test"
    assert shifted.decision_p.p == pytest.approx(22 / 1024)
    assert shifted.power is not None and shifted.power.mde is not None


def test_a_skewed_sample_the_mean_refuses_is_decided_by_its_median() -> None:
    """Right-skewed differences: the mean's skewness guard makes a `less` claim
    inconclusive; the median decides it."""
    rng = np.random.default_rng(4)
    for _ in range(200):
        d = np.exp(rng.normal(size=12)) - 3.0
        mean = evaluate_claim(_median_claim("less").model_copy(update={"estimand": "mean"}),
                              _differences(d))
        if mean.verdict == "inconclusive" and "skewed" in mean.reason:
            break
    else:
        pytest.fail("no skewed sample found")
    median = evaluate_claim(_median_claim("less"), _differences(d))
    assert median.verdict in ("pass", "fail") and "sign test" in median.reason


def test_too_few_pairs_for_a_median_contrast() -> None:
    evaluation = evaluate_claim(_median_claim(), _differences([1.0, 2.0, 3.0, 4.0, 5.0]))
    assert evaluation.verdict == "fail" and "no median contrast of 5 pairs" in evaluation.reason
    assert evaluation.power is not None and evaluation.power.mde is None


def test_the_median_estimand_is_in_the_spec_hash_and_the_mean_is_not() -> None:
    median = _median_claim()
    mean = median.model_copy(update={"estimand": "mean"})
    assert "estimand" in median.model_dump() and "estimand" not in mean.model_dump()
