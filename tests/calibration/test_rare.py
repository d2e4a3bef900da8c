"""Associations with a rare binary outcome on simulated nulls (issue 25 #2).

Each test runs the gate (``after``) and asserts its false-pass rate is within the
bound, and the old rule (``before``: the percentile interval with eventless draws
left out) and asserts it is not. The ``after`` scenarios fail on the code before
the permutation rule (checked: the old evaluator passed 1-event nulls at 0.70).
"""

from __future__ import annotations

import pytest

from calibration import MODULES, fast


def test_the_module_is_registered() -> None:
    assert "rare" in MODULES


@pytest.mark.parametrize("events", [1, 2, 3])
def test_exactly_k_events_in_40_units(events: int) -> None:
    after, scenario = fast(f"rare.events_{events}.after")
    assert after.datasets >= 300 and after.rate <= scenario.bound
    before, _ = fast(f"rare.events_{events}.before")
    assert before.rate > scenario.bound


def test_five_events_in_40_units() -> None:
    # the old rule's 0.10 is near the bound: only the gate's rate is asserted here
    after, scenario = fast("rare.events_5.after")
    assert after.datasets >= 300 and after.rate <= scenario.bound


@pytest.mark.parametrize("setting", ["bernoulli", "grid"])
def test_bernoulli_and_the_whole_range(setting: str) -> None:
    after, scenario = fast(f"rare.{setting}.after")
    assert after.datasets >= 500 and after.rate <= scenario.bound
    before, _ = fast(f"rare.{setting}.before")
    assert before.rate > scenario.bound
