"""beats_baseline decides on every baseline, and no outcome leaks into a baseline.

`calibration.beats_baseline` describes the settings. Each test runs
the gate's rule ("after") with at least 300 datasets and asserts its bound, and
where the old code was wrong runs the old rule ("before", reimplemented there)
and asserts it breaks the same bound, so the test could fail. The by-target
cross-validation and the null claim are the study's extra rows (slow).
"""

from __future__ import annotations

import pytest

from calibration import Rate, Scenario, fast, run
from calibration.beats_baseline import SCENARIOS, target_prior_spearman

BY_NAME = {scenario.name: scenario for scenario in SCENARIOS}


def _rate(name: str) -> Rate:
    scenario: Scenario = BY_NAME[name]
    assert scenario.fast_datasets >= 300
    rate = run(scenario, scenario.fast_datasets, seed=0)
    print(rate.line())
    return rate


def test_a_claim_tied_with_one_baseline_passes_at_most_at_the_nominal_rate() -> None:
    rate = _rate("beats_baseline.tied_baseline.after")
    assert rate.rate <= BY_NAME["beats_baseline.tied_baseline.after"].bound


def test_testing_only_the_strongest_baseline_passed_it_too_often() -> None:
    rate = _rate("beats_baseline.tied_baseline.before")
    assert rate.rate > BY_NAME["beats_baseline.tied_baseline.before"].bound


@pytest.mark.parametrize("rule", ["after", pytest.param("by_target", marks=pytest.mark.slow)])
def test_an_honest_target_prior_does_not_predict_noise(rule: str) -> None:
    rate = _rate(f"beats_baseline.noise_leak.{rule}")
    assert rate.rate <= BY_NAME[f"beats_baseline.noise_leak.{rule}"].bound


def test_averaging_over_ties_made_the_target_prior_predict_noise() -> None:
    rate = _rate("beats_baseline.noise_leak.before")
    assert rate.rate > BY_NAME["beats_baseline.noise_leak.before"].bound


def test_the_target_prior_on_noise_is_at_most_zero_on_average_unless_averaged() -> None:
    means = {rule: target_prior_spearman(rule, 300) for rule in ("before", "after", "by_target")}
    print("target prior mean Spearman on 6 x 7 noise pairs (300 datasets):", means)
    assert means["before"] > 0.25  # the outcome leaked into its own prediction
    assert means["after"] < 0.0 and means["by_target"] < 0.0


def test_a_planted_pair_level_signal_is_found() -> None:
    rate = _rate("beats_baseline.planted_pairs.after")
    assert rate.rate <= BY_NAME["beats_baseline.planted_pairs.after"].bound


def test_the_leaking_target_prior_hid_the_planted_signal() -> None:
    rate = _rate("beats_baseline.planted_pairs.before")
    assert rate.rate > BY_NAME["beats_baseline.planted_pairs.before"].bound


@pytest.mark.slow
def test_the_planted_signal_is_found_under_leave_one_target_out_baselines() -> None:
    rate = _rate("beats_baseline.planted_pairs.by_target")
    assert rate.rate <= BY_NAME["beats_baseline.planted_pairs.by_target"].bound


@pytest.mark.slow
@pytest.mark.parametrize("rule", ["before", "after", "by_target"])
def test_a_claim_on_noise_passes_at_most_at_the_nominal_rate(rule: str) -> None:
    rate = _rate(f"beats_baseline.noise_claim.{rule}")
    assert rate.rate <= BY_NAME[f"beats_baseline.noise_claim.{rule}"].bound


@pytest.mark.parametrize("kind", ["covariate", "fitted"])
def test_the_targets_own_feature_does_not_beat_the_target_prior(kind: str) -> None:
    """Issue 25 #1: the claim carries nothing beyond the target prior's inputs; it
    passed 40/40 before its own target part competed (fails on the code before)."""
    after, scenario = fast(f"beats_baseline.own_feature_{kind}.after")
    assert after.datasets >= 100 and after.rate <= scenario.bound
    before, _ = fast(f"beats_baseline.own_feature_{kind}.before")
    assert before.rate > scenario.bound

