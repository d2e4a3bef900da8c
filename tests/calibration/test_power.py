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
from calibration.power import CONTRAST_MISS, MISS_BOUND, MISS_FLOOR, SCENARIOS, planted

BY_NAME = {scenario.name: scenario for scenario in SCENARIOS}


def _rate(scenario: Scenario) -> float:
    rate = run(scenario, scenario.fast_datasets, seed=0)
    design, rule = scenario.name.split(".")[1:]
    print(f"{rate.line()}; planted mde {planted(design, rule).mde:.4f}")
    return rate.rate


FAST = ["cluster", "crossed12"]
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


@pytest.mark.parametrize("design", ["contrast15", "contrast", "contrast30"])
def test_the_contrasts_mde_has_78_to_85_percent_power(design: str) -> None:
    """Issue 25 #5: at 15, 20 and 30 pairs the power at the reported mde is within
    [0.78, 0.85]: the exact 95% interval of the miss rate reaches into [0.15, 0.22]
    (the t formula's mde was missed 0.27 of the time at n = 20 with the guard)."""
    after = BY_NAME[f"power.{design}.after"]
    rate = run(after, 500, seed=0)
    print(f"{rate.line()}; planted mde {planted(design, 'after').mde:.4f}")
    low, high = CONTRAST_MISS
    assert rate.low <= high and rate.high >= low, rate.line()


def test_the_t_formulas_mde_is_missed_too_often_at_15_pairs() -> None:
    before = BY_NAME["power.contrast15.before"]
    rate = run(before, 500, seed=0)
    print(rate.line())
    assert rate.low > CONTRAST_MISS[1], rate.line()


def test_at_10_pairs_no_effect_has_80_percent_power_and_none_is_reported() -> None:
    """The skewness guard refuses about a third of symmetric samples of 10 whatever the
    effect: at 3 sd the gate passes fewer than 80% of them, and it reports no mde."""
    import numpy as np

    from calibration.power import DESIGNS, _paired_data, _paired_of
    from gate_service.claims import evaluate_claim

    claim = DESIGNS["contrast"].spec
    rng = np.random.default_rng(3)
    verdicts = [evaluate_claim(claim, _paired_data(_paired_of(10)(rng, 3.0))) for _ in range(200)]
    passed = sum(v.verdict == "pass" for v in verdicts) / len(verdicts)
    assert passed < 0.8, passed
    assert all(v.power is not None and v.power.mde is None for v in verdicts)
