"""Peeking (issue 27): re-evaluating a null association after each of 10 batches of 8
units passes about 0.10 of datasets under the old rule, and at most the one-sided 0.025
(plus the Monte Carlo slack of 300 datasets) under the open-ended default and under each
spending function (`calibration.sequential`), on the association and on a paired
contrast. Pocock's early looks test at one-sided levels near 0.004 at 16-40 units,
where the association's percentile interval alone undercovered (0.053 of null
datasets); its pass now also needs the permutation p below the level."""

from __future__ import annotations

import pytest

from calibration import run
from calibration.sequential import BOUND, SCENARIOS

BY_NAME = {scenario.name: scenario for scenario in SCENARIOS}


def test_peeking_at_alpha_lifts_the_false_pass_rate() -> None:
    before = BY_NAME["sequential.peeking.before"]
    rate = run(before, before.fast_datasets, seed=0)
    print(rate.line())
    assert rate.low > before.nominal  # the exact 95% interval lies above 0.025
    assert rate.rate > BOUND


@pytest.mark.parametrize("rule", ["open_ended", "obrien_fleming", "pocock", "contrast.pocock"])
def test_counted_looks_hold_the_level(rule: str) -> None:
    scenario = BY_NAME[f"sequential.peeking.{rule}"]
    assert scenario.fast_datasets >= 200
    rate = run(scenario, scenario.fast_datasets, seed=0)
    print(rate.line())
    assert rate.rate <= scenario.bound
