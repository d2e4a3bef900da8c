"""Paired contrasts on simulated data: null false passes above n = 20, small-n coverage.

Each test runs the gate's scenario (``after``) and asserts its rate is within the
bound, and runs the old rule (``before``) and asserts it is not: the test fails on
the code before the sign-flip condition at every n and the small-n t interval.
"""

from __future__ import annotations

import pytest

from calibration import MODULES, fast


def test_the_module_is_registered() -> None:
    assert "contrasts" in MODULES


@pytest.mark.parametrize("setting", ["null_n21", "null_n25"])
def test_null_contrasts_above_twenty_pairs_hold_the_level(setting: str) -> None:
    after, scenario = fast(f"contrasts.{setting}.after")
    assert after.datasets >= 300 and after.rate <= scenario.bound
    before, _ = fast(f"contrasts.{setting}.before")
    assert before.rate > scenario.bound


@pytest.mark.parametrize("setting", ["coverage_n5", "coverage_n10"])
def test_small_n_intervals_cover(setting: str) -> None:
    after, scenario = fast(f"contrasts.{setting}.after")
    assert after.datasets >= 300 and after.rate <= scenario.bound
    before, _ = fast(f"contrasts.{setting}.before")
    assert before.rate > scenario.bound
