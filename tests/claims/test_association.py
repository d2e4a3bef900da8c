"""Associations: planted and null pairwise laws, directions, degenerate data."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from gate_service.claims import ClaimData, decisions_only, evaluate_claim
from tests.claims.datasets import CROSSED, distance_law, distance_world


def test_planted_negative_law_passes() -> None:
    data = distance_world(-0.8)
    evaluation = evaluate_claim(distance_law(), data)
    assert evaluation.verdict == "pass", evaluation.reason
    assert (evaluation.n_units, evaluation.n_rows, evaluation.n_clusters) == (56, 112, 8)
    assert evaluation.ci is not None and evaluation.ci[1] < 0
    distance = [u.covariates["distance"] for u in data.table.units]
    gain = [u.measures["transfer_gain"] for u in data.table.units]
    assert evaluation.estimate == pytest.approx(stats.spearmanr(distance, gain).statistic)
    assert evaluation.metric is not None and evaluation.metric.name == "spearman"
    assert evaluation.reason.startswith("spearman(distance, transfer_gain) -0.9")
    assert evaluation.reason.endswith("lies below 0")
    # power for the crossed design: on Fisher's z scale, from the bootstrap standard error
    assert evaluation.power is not None and evaluation.power.mde is not None
    se, r = evaluation.tests["bootstrap"]["standard_error"], evaluation.estimate
    assert r is not None
    assert evaluation.power.mde == pytest.approx(np.tanh(2.8015852 * se / (1 - r * r)), abs=1e-6)
    assert evaluation.power.mde > np.tanh(2.8015852 / np.sqrt(53))  # the iid Pearson formula


@pytest.mark.parametrize("dataset_seed", [0, 1, 2])
def test_null_law_fails(dataset_seed: int) -> None:
    evaluation = evaluate_claim(distance_law(), distance_world(0.0, dataset_seed=dataset_seed))
    assert evaluation.verdict == "fail", evaluation.reason
    assert evaluation.ci is not None and evaluation.ci[0] < 0 < evaluation.ci[1]


def test_direction_matters() -> None:
    data = distance_world(-0.8)
    assert evaluate_claim(distance_law(direction="positive"), data).verdict == "fail"
    assert evaluate_claim(distance_law(direction="nonzero"), data).verdict == "pass"


def test_pearson_and_measure_x() -> None:
    data = distance_world(-0.8)
    evaluation = evaluate_claim(
        distance_law(metric="pearson", x={"measure": "success_transfer"}, direction="positive"),
        data,
    )
    x = [u.measures["success_transfer"] for u in data.table.units]
    y = [u.measures["transfer_gain"] for u in data.table.units]
    assert evaluation.estimate == pytest.approx(np.corrcoef(x, y)[0, 1])


def test_constant_outcome_is_inconclusive_not_nan() -> None:
    data = distance_world(-0.8)
    evaluation = evaluate_claim(distance_law(outcome="n_eval"), data)
    assert evaluation.verdict == "inconclusive"
    assert "n_eval is constant over the 56 units" in evaluation.reason
    assert evaluation.estimate is None and evaluation.ci is None


def test_too_few_units_is_inconclusive_with_the_count_needed() -> None:
    evaluation = evaluate_claim(
        distance_law(
            bootstrap={"scheme": "iid"}, where={"source": "b00", "target": ["b01", "b02", "b03"]}
        ),
        distance_world(-0.8),
    )
    assert evaluation.verdict == "inconclusive"
    assert evaluation.reason == "3 independent units: a correlation needs at least 5"


def test_too_few_clusters_is_inconclusive_with_the_count_needed() -> None:
    evaluation = evaluate_claim(
        distance_law(where={"target": ["b01", "b02", "b03", "b04"]}), distance_world(-0.8)
    )
    assert evaluation.verdict == "inconclusive"
    assert evaluation.reason == (
        "4 levels of 'target': a crossed bootstrap needs at least 5 clusters per key"
    )


def test_stratified_scheme_reports_strata() -> None:
    evaluation = evaluate_claim(
        distance_law(bootstrap={"scheme": "stratified", "keys": ["target_class"]}),
        distance_world(-0.8),
    )
    assert evaluation.verdict == "pass"
    assert evaluation.n_clusters == 3
    assert evaluation.bootstrap is not None and evaluation.bootstrap.keys == ("target_class",)


def test_bca_interval() -> None:
    evaluation = evaluate_claim(
        distance_law(bootstrap={**CROSSED, "interval": "bca"}), distance_world(-0.8)
    )
    assert evaluation.verdict == "pass"
    assert evaluation.bootstrap is not None and evaluation.bootstrap.interval == "bca"


def test_seeds_counted_as_units_need_and_report_the_exception() -> None:
    data = distance_world(-0.8)
    evaluation = evaluate_claim(
        distance_law(
            unit=["source", "target", "seed"], unit_exception="pseudo-replication on purpose"
        ),
        data,
    )
    assert (evaluation.n_units, evaluation.n_rows) == (112, 112)
    assert evaluation.unit == ("source", "target", "seed")
    assert evaluation.unit_exception == "pseudo-replication on purpose"
    collapsed = evaluate_claim(distance_law(), data)
    assert collapsed.unit == ("source", "target") and collapsed.unit_exception is None


def test_one_way_cluster_on_a_crossed_design_warns_and_reports_the_wider_interval() -> None:
    data = distance_world(-0.8)
    by_target = {"scheme": "cluster", "keys": ["target"]}
    evaluation = evaluate_claim(distance_law(bootstrap=by_target), data)
    assert evaluation.bootstrap is not None
    assert evaluation.bootstrap.interval == "cluster_t_and_crossed"
    # the crossing warning, then the scheme_exception's (the design is shared)
    assert len(evaluation.warnings) == 2
    assert "used because of the scheme_exception" in evaluation.warnings[1]
    warning = evaluation.warnings[0]
    assert warning.startswith(
        "bootstrap: a one-way cluster bootstrap by 'target' on a crossed design (8 levels of "
        "'source' each recur in several levels of 'target')"
    )
    assert warning.endswith("declare scheme: crossed, keys: [target, source]")
    entry = evaluation.tests["bootstrap"]
    cluster_t, crossed = entry["cluster_t"]["ci"], entry["crossed"]["ci"]
    assert entry["crossed"]["keys"] == ["target", "source"] and entry["cluster_t"]["df"] == 7
    assert evaluation.ci == pytest.approx(
        (min(cluster_t[0], crossed[0]), max(cluster_t[1], crossed[1]))
    )
    assert evaluation.p_boot == pytest.approx(
        max(entry["cluster_t"]["p"], entry["crossed"]["p_boot"])
    )
    # the crossed half is the crossed scheme's own interval, from the claim's seed
    own = distance_law(bootstrap={"scheme": "crossed", "keys": ["target", "source"]})
    assert tuple(crossed) == pytest.approx(evaluate_claim(own, data).ci, rel=1e-12)


def test_cluster_on_nested_units_is_the_cluster_t_interval_on_fishers_z() -> None:
    # one source per target: the source key recurs in no second cluster, nothing is crossed
    data = distance_world(-0.8)
    pairs = [(f"b{i:02d}", f"b{(i + 1) % 8:02d}") for i in range(8)]
    kept = [u for u in data.table.units if (u.unit["source"], u.unit["target"]) in pairs]
    table = data.table.model_copy(update={"units": kept, "n_units": len(kept)})
    nested = ClaimData(experiment=data.experiment, table=table, rows=data.rows)
    evaluation = evaluate_claim(
        distance_law(bootstrap={"scheme": "cluster", "keys": ["target"]}), nested
    )
    assert evaluation.bootstrap is not None and evaluation.bootstrap.interval == "cluster_t"
    assert evaluation.warnings == ()
    entry = evaluation.tests["bootstrap"]
    # Fisher's z: atanh(r) +- t(G - 1) se / (1 - r^2), se the bootstrap's times sqrt(G/(G-1))
    r = evaluation.estimate
    assert r is not None and r < -0.5  # far from 0, where the z scale matters
    se = entry["standard_error"] * np.sqrt(8 / 7)
    low, high = stats.t.interval(0.95, 7, loc=np.arctanh(r), scale=se / (1 - r * r))
    assert evaluation.ci == pytest.approx((np.tanh(low), np.tanh(high)), rel=1e-12)
    raw = stats.t.interval(0.95, 7, loc=r, scale=se)  # the raw-scale interval it replaced
    assert evaluation.ci[1] - r > raw[1] - r and r - evaluation.ci[0] < r - raw[0]
    t = np.arctanh(r) / (se / (1 - r * r))
    assert entry["cluster_t"]["p"] == pytest.approx(2 * stats.t.sf(abs(t), 7), rel=1e-12)
    assert entry["cluster_t"]["scale"] == "fisher_z"


def test_crossed_and_iid_schemes_keep_the_bootstrap_interval() -> None:
    evaluation = evaluate_claim(distance_law(), distance_world(-0.8))
    assert evaluation.bootstrap is not None and evaluation.bootstrap.interval == "percentile"
    assert evaluation.warnings == (
        "bootstrap: the stated crossed scheme is weaker than the design's, shared over "
        "['source', 'target'] (units are pairs of 'source' and 'target', two roles over one "
        "entity set (synthetic_body): a unit's two entities each recur in other units in "
        "either role); used because of the scheme_exception",
    )
    iid = evaluate_claim(distance_law(bootstrap={"scheme": "iid"}), distance_world(-0.8))
    assert iid.bootstrap is not None and iid.bootstrap.interval == "percentile"


def _noise_data(n: int, seed: int, slope: float = 0.0) -> ClaimData:
    from calibration.data import claim_data
    from calibration.sequential import NOISE

    rng = np.random.default_rng(seed)
    x, y = rng.standard_normal(n), rng.standard_normal(n)
    y = y + slope * x
    rows = [
        ({"seed": f"{i:04d}"}, None, {"y": float(y[i])}, {"x": float(x[i])}) for i in range(n)
    ]
    return claim_data(NOISE, rows)


def _scipy_exact_spearman_p(x: np.ndarray, y: np.ndarray) -> float:
    ry = stats.rankdata(y) - (y.size + 1) / 2

    def statistic(a: np.ndarray, axis: int = -1) -> np.ndarray:
        return np.sum((stats.rankdata(a, axis=axis) - (a.shape[axis] + 1) / 2) * ry, axis=axis)

    result = stats.permutation_test(
        (x,), statistic, permutation_type="pairings", alternative="greater", vectorized=True,
        n_resamples=np.inf,
    )
    return float(result.pvalue)


def test_an_iid_pass_also_needs_the_permutation_p_below_the_level() -> None:
    from calibration.sequential import peeking_spec
    from gate_service.stats import permutation_correlation_test

    # 8 null units at the open-ended first look's level (alpha 0.0304): the percentile
    # interval lies above 0, but x permuted against y is not rare enough
    spec = peeking_spec().model_copy(update={"alpha": 0.0304})
    data = _noise_data(8, 133)
    evaluation = evaluate_claim(spec, data)
    assert evaluation.ci is not None and evaluation.ci[0] > 0.0
    assert evaluation.verdict == "fail", evaluation.reason
    x = np.array([u.covariates["x"] for u in data.table.units])
    y = np.array([u.measures["y"] for u in data.table.units])
    entry = evaluation.tests["permutation"]
    again = permutation_correlation_test(
        x, y, kind="spearman", rng=np.random.default_rng([spec.seed, 3]), n_resamples=10_000
    )
    assert entry["p"] == again.p_greater and entry["level"] == pytest.approx(0.0152)
    assert entry["p"] >= entry["level"] and "but the Monte Carlo permutation" in evaluation.reason
    # against scipy's exact test over all 8! pairings (Monte Carlo sd <= 0.0015)
    assert abs(entry["p"] - _scipy_exact_spearman_p(x, y)) < 0.006
    # the family adjusts the larger of the two p-values, on the two-sided scale
    assert evaluation.decision_p is not None and evaluation.decision_p.test == "permutation"
    assert evaluation.decision_p.p == pytest.approx(2 * entry["p"])


def test_an_iid_pass_records_its_permutation_p_as_part_of_the_deciding_p() -> None:
    from calibration.sequential import peeking_spec

    evaluation = evaluate_claim(peeking_spec(), _noise_data(16, 42))
    assert evaluation.verdict == "pass", evaluation.reason
    entry = evaluation.tests["permutation"]
    assert entry["p"] < entry["level"] == 0.025 and not entry["exact"]
    assert entry["p_decision"] == pytest.approx(2 * entry["p"])
    assert evaluation.decision_p is not None and evaluation.p_boot is not None
    assert evaluation.decision_p.p == pytest.approx(max(evaluation.p_boot, entry["p_decision"]))


def test_at_seven_units_every_pairing_is_listed() -> None:
    from calibration.sequential import peeking_spec

    data = _noise_data(7, 0, slope=5.0)
    evaluation = evaluate_claim(peeking_spec(), data)
    assert evaluation.verdict == "pass", evaluation.reason
    entry = evaluation.tests["permutation"]
    assert entry["exact"] and entry["n_permutations"] == 5040
    x = np.array([u.covariates["x"] for u in data.table.units])
    y = np.array([u.measures["y"] for u in data.table.units])
    assert entry["p"] == pytest.approx(_scipy_exact_spearman_p(x, y), abs=1e-12)
    assert "the exact permutation p" in evaluation.reason


@pytest.mark.parametrize("slope", [-0.8, 0.0])
def test_decisions_only_drops_the_design_simulation_and_nothing_else(slope: float) -> None:
    # calibration counts thousands of verdicts inside decisions_only(): they must be the
    # stored verdicts, byte for byte, less the units-needed simulation the report reads
    data = distance_world(slope)
    full = evaluate_claim(distance_law(), data)
    with decisions_only():
        bare = evaluate_claim(distance_law(), data)
    assert "design_simulation" in full.tests and "design_simulation" not in bare.tests
    tests = {k: v for k, v in full.tests.items() if k != "design_simulation"}
    assert bare.model_dump() == full.model_copy(update={"tests": tests}).model_dump()
    assert "design_simulation" in evaluate_claim(distance_law(), data).tests  # reset after
