"""A mean contrast on skewed null differences (issue 25 #4).

The gate (``after``) must hold the one-sided level; the old rule (``before``: the
t interval and the sign-flip test, both assuming symmetry) must not at n = 10 and
20. The ``after`` scenarios fail on the code before the skewness guard (checked:
there the gate is the old rule, 0.149 at n = 10).
"""

from __future__ import annotations

import pytest

from calibration import MODULES, Rate, Scenario, run
from calibration.skew import SCENARIOS

BY_NAME = {scenario.name: scenario for scenario in SCENARIOS}


def _rate(name: str) -> tuple[Rate, Scenario]:
    scenario = BY_NAME[name]
    rate = run(scenario, scenario.fast_datasets)
    print(rate.line(), f"(bound {scenario.bound:g}, nominal {scenario.nominal:g})")
    return rate, scenario


def test_the_module_is_registered() -> None:
    assert "skew" in MODULES


@pytest.mark.parametrize("n", [10, 20])
def test_skewed_nulls_hold_the_level(n: int) -> None:
    after, scenario = _rate(f"skew.lognormal_{n}.after")
    assert after.datasets >= 500 and after.rate <= scenario.bound
    before, _ = _rate(f"skew.lognormal_{n}.before")
    assert before.rate > scenario.bound


def test_skewed_nulls_hold_the_level_at_40() -> None:
    after, scenario = _rate("skew.lognormal_40.after")
    assert after.datasets >= 500 and after.rate <= scenario.bound
