"""Looks at small levels for the kinds beside association and contrast, and for the
cluster, crossed and shared schemes (issue 27; `calibration.sequential_kinds`,
`calibration.sequential_schemes`): a null re-evaluated after each of 10 batches passes
at most the one-sided 0.025 (plus the Monte Carlo slack of the datasets run) under the
open-ended default and under a 10-look O'Brien-Fleming plan, and one test at the
open-ended look-2 level (two-sided 0.0076) passes at most its one-sided 0.0038 (plus
three binomial standard errors at 2,000 datasets)."""

from __future__ import annotations

import pytest

from calibration import run
from calibration.sequential_kinds import SCENARIOS as KINDS
from calibration.sequential_schemes import SCENARIOS as SCHEMES

BY_NAME = {scenario.name: scenario for scenario in [*KINDS, *SCHEMES]}


@pytest.mark.slow  # 10-90 s each (docs/sequential.md)
@pytest.mark.parametrize("name", sorted(BY_NAME))
def test_a_null_holds_the_level(name: str) -> None:
    scenario = BY_NAME[name]
    rate = run(scenario, scenario.fast_datasets, seed=0)
    print(rate.line(), f"(bound {scenario.bound:.4f})")
    assert rate.rate <= scenario.bound
