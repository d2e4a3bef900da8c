"""The one replicate collapse (`gate_service.units.collapse_measures`), by hand."""

from __future__ import annotations

from gate_service.units import collapse_measures
from tests.claims.test_frame import ARMS


def test_pooled_proportion_summed_trials_and_mean() -> None:
    replicates = [
        {"success": 0.5, "n_eval": 10, "score": 1.0},
        {"success": 0.1, "n_eval": 30, "score": 2.0},
    ]
    out = collapse_measures(ARMS, replicates)
    # (0.5 * 10 + 0.1 * 30) / 40 = 8 / 40; the trials stay an int count
    assert out == {"success": 8.0 / 40.0, "n_eval": 40, "score": 1.5}
    assert type(out["n_eval"]) is int


def test_zero_pooled_trials_fall_back_to_the_mean() -> None:
    replicates = [
        {"success": 0.0, "n_eval": 0, "score": 1.0},
        {"success": 1.0, "n_eval": 0, "score": 1.0},
    ]
    assert collapse_measures(ARMS, replicates)["success"] == 0.5


def test_float_counts_are_summed_exactly_in_any_order() -> None:
    # a claim's second collapse reads floats; math.fsum, not a left-to-right sum
    values = [1e16, 1.0, -1e16]
    replicates = [{"success": 0.5, "n_eval": v, "score": 0.0} for v in values]
    assert collapse_measures(ARMS, replicates)["n_eval"] == 1.0
    assert collapse_measures(ARMS, replicates[::-1])["n_eval"] == 1.0
