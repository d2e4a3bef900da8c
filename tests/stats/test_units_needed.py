"""Units needed: exact values against hand computation and statsmodels, and the promised
power checked by simulation at three designs (iid Pearson, paired contrast, clusters)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats
from statsmodels.stats.power import TTestPower

from gate_service.stats.units_needed import (
    levels_from_standard_error,
    units_for_correlation,
    units_for_mean_difference,
)
from gate_service.verdicts.units_needed import before_data, from_verdict

Z = stats.norm.ppf(0.975) + stats.norm.ppf(0.8)


def test_fisher_z_matches_the_closed_form() -> None:
    for r in (0.1, 0.3, 0.5):
        expected = math.ceil((Z / math.atanh(r)) ** 2 + 3)
        assert units_for_correlation(r, metric="pearson").units == expected
    assert units_for_correlation(0.3).units == 85  # the textbook value (Cohen 1988: 85)


def test_spearman_adds_bonett_wrights_variance() -> None:
    r = 0.4
    expected = math.ceil((1 + r * r / 2) * (Z / math.atanh(r)) ** 2 + 3)
    assert units_for_correlation(r, metric="spearman").units == expected
    assert expected > units_for_correlation(r, metric="pearson").units


@pytest.mark.parametrize("effect", [0.2, 0.5, 0.8])
def test_paired_t_matches_statsmodels(effect: float) -> None:
    exact = TTestPower().solve_power(effect_size=effect, alpha=0.05, power=0.8)
    needed = units_for_mean_difference(effect, 1.0).units
    # statsmodels solves the noncentral t exactly; ours is the central-t approximation,
    # the usual planning formula, which errs by at most one unit here
    assert needed in (math.ceil(exact), math.ceil(exact) + 1)


def test_scaling_a_pilot_standard_error() -> None:
    # a pilot of 10 clusters with se 0.1 reaches 0.05 at 10 * (Z * 0.1 / 0.05)^2 clusters
    assert levels_from_standard_error(0.05, 0.1, 10).units == math.ceil(10 * (Z * 2) ** 2)
    assert levels_from_standard_error(1.0, 1e-4, 10).units == 2  # never below two levels


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: units_for_correlation(0.0), "effect must be non-zero"),
        (lambda: units_for_correlation(1.0), "effect: a correlation's magnitude"),
        (lambda: units_for_correlation(0.3, metric="kendall"), "metric must be"),
        (lambda: units_for_mean_difference(0.3, 0.0), "sd must be positive"),
        (lambda: levels_from_standard_error(0.3, 0.1, 1), "levels"),
    ],
)
def test_bad_input_names_the_parameter(call: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        call()  # type: ignore[operator]


REPS = 4000


def _rate(hits: np.ndarray) -> tuple[float, tuple[float, float]]:
    """A rejection rate and its 99% Clopper-Pearson interval."""
    k, n = int(hits.sum()), hits.size
    low = stats.beta.ppf(0.005, k, n - k + 1) if k else 0.0
    high = stats.beta.ppf(0.995, k + 1, n - k) if k < n else 1.0
    return k / n, (float(low), float(high))


def _holds(hits: np.ndarray) -> None:
    rate, (low, high) = _rate(hits)
    assert abs(rate - 0.8) <= 0.05, (rate, low, high)


def test_simulated_power_iid_pearson() -> None:
    rng = np.random.default_rng(1)
    r = 0.3
    n = units_for_correlation(r).units
    x = rng.standard_normal((REPS, n))
    y = r * x + math.sqrt(1 - r * r) * rng.standard_normal((REPS, n))
    xc = x - x.mean(axis=1, keepdims=True)
    yc = y - y.mean(axis=1, keepdims=True)
    rho = (xc * yc).sum(axis=1) / np.sqrt((xc**2).sum(axis=1) * (yc**2).sum(axis=1))
    t = rho * np.sqrt((n - 2) / (1 - rho**2))
    _holds(2 * stats.t.sf(np.abs(t), n - 2) < 0.05)


def test_simulated_power_paired_contrast() -> None:
    rng = np.random.default_rng(2)
    delta, sd = 0.4, 1.0
    n = units_for_mean_difference(delta, sd).units
    d = delta + sd * rng.standard_normal((REPS, n))
    t = d.mean(axis=1) / (d.std(axis=1, ddof=1) / math.sqrt(n))
    _holds(2 * stats.t.sf(np.abs(t), n - 1) < 0.05)


def test_simulated_power_clusters_scaled_from_a_pilot() -> None:
    """Units in clusters (ICC 0.3, 5 units each): the pilot's cluster standard error at
    8 clusters, scaled, gives the clusters at which the cluster-t test has 80% power."""
    rng = np.random.default_rng(3)
    icc, per, delta = 0.3, 5, 0.25

    def cluster_means(reps: int, clusters: int) -> np.ndarray:
        shared = math.sqrt(icc) * rng.standard_normal((reps, clusters, 1))
        own = math.sqrt(1 - icc) * rng.standard_normal((reps, clusters, per))
        return (delta + shared + own).mean(axis=2)

    # the pilot's standard error: its expected value at 8 clusters (the design, not one draw)
    pilot_se = math.sqrt((icc + (1 - icc) / per) / 8)
    clusters = levels_from_standard_error(delta, pilot_se, 8).units
    means = cluster_means(REPS, clusters)
    t = means.mean(axis=1) / (means.std(axis=1, ddof=1) / math.sqrt(clusters))
    _holds(2 * stats.t.sf(np.abs(t), clusters - 1) < 0.05)


def test_a_verdict_says_its_units_needed_under_its_scheme() -> None:
    crossed = {
        "kind": "association",
        "estimate": -0.0289,
        "n_units": 812,
        "n_clusters": 29,
        "metric": {"name": "spearman", "value": -0.0289},
        "bootstrap": {"scheme": "crossed", "keys": ["source", "target"]},
        "power": {"mde": 0.2612, "standard_error": 0.0954},
    }
    plan = from_verdict(crossed, {"direction": "negative"})
    assert plan is not None and plan.per_key == ("source", "target")
    assert plan.needed.units == math.ceil(29 * (Z * 0.0954 / 0.0289) ** 2)
    assert plan.text().startswith("80% power at an effect of 0.0289 needs ")
    assert plan.text().endswith("levels of each of source, target (now 29) [se_scaling]")
    # an effect on the wrong side of the claimed direction: nothing to plan for
    assert from_verdict(crossed, {"direction": "positive"}) is None
    assert from_verdict({**crossed, "power": {"mde": None}}, {}) is None


def test_before_data_refuses_a_design_that_needs_a_pilot() -> None:
    contrast = {"name": "c", "kind": "contrast"}
    assert before_data(contrast, 0.5, sd=1.0).needed.units == 34
    with pytest.raises(ValueError, match="--sd"):
        before_data(contrast, 0.5)
    crossed = {"name": "a", "kind": "association", "bootstrap": {"scheme": "crossed"}}
    with pytest.raises(ValueError, match="bootstrap.scheme: a crossed design"):
        before_data(crossed, 0.3)
