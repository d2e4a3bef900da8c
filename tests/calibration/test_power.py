"""The reported mde is detected about 80% of the time (`calibration.power`).

An effect equal to the mde the gate reports is planted (its expected estimate equals
the mde) and the gate's miss rate must lie in [0.08, 0.35] (power in [0.65, 0.92]);
the old iid formula's mde, planted the same way, is missed far more often than 0.35
on the crossed and cluster designs. The 29-body crossed design takes over a minute
(slow); its 12-body variant runs every time.
"""

from __future__ import annotations

import pytest

from calibration import Scenario, run
from calibration.power import MISS_BOUND, MISS_FLOOR, SCENARIOS, planted

BY_NAME = {scenario.name: scenario for scenario in SCENARIOS}


def _rate(scenario: Scenario) -> float:
    rate = run(scenario, scenario.fast_datasets, seed=0)
    design, rule = scenario.name.split(".")[1:]
    print(f"{rate.line()}; planted mde {planted(design, rule).mde:.4f}")
    return rate.rate


FAST = ["contrast", "cluster", "crossed12"]
SLOW = [pytest.param("crossed", marks=pytest.mark.slow)]


@pytest.mark.parametrize("design", [*FAST, *SLOW])
def test_the_reported_mde_has_80_percent_power(design: str) -> None:
    after = BY_NAME[f"power.{design}.after"]
    assert after.fast_datasets >= 300 and after.bound == MISS_BOUND
    assert MISS_FLOOR <= _rate(after) <= after.bound


@pytest.mark.parametrize("design", ["cluster", "crossed12", *SLOW])
def test_the_old_formulas_mde_is_missed_far_more_often(design: str) -> None:
    before = BY_NAME[f"power.{design}.before"]
    assert _rate(before) > before.bound
