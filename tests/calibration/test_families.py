"""Family-wise false passes of null contrasts under Holm: the deciding p holds the level,
the bootstrap p (the old rule) does not (`calibration.families`)."""

from __future__ import annotations

import pytest

from calibration import Scenario, run
from calibration.families import SCENARIOS

BY_NAME = {scenario.name: scenario for scenario in SCENARIOS}


def _rate(scenario: Scenario) -> float:
    rate = run(scenario, scenario.fast_datasets, seed=0)
    print(rate.line())
    return rate.rate


@pytest.mark.parametrize("n", [6, 8])
def test_holm_over_the_deciding_p_holds_the_family_wise_level(n: int) -> None:
    after = BY_NAME[f"families.n{n}.after"]
    assert after.fast_datasets >= 300
    assert _rate(after) <= after.bound


@pytest.mark.parametrize("n", [6, 8])
def test_holm_over_the_bootstrap_p_does_not(n: int) -> None:
    before = BY_NAME[f"families.n{n}.before"]
    assert _rate(before) > before.bound
