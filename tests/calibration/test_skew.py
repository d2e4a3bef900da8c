"""A mean contrast on skewed null differences (issue 25 #4).

The gate (``after``) must hold the one-sided level; the old rule (``before``: the
t interval and the sign-flip test, both assuming symmetry) must not at n = 10 and
20. The ``after`` scenarios fail on the code before the skewness guard (checked:
there the gate is the old rule, 0.149 at n = 10).
"""

from __future__ import annotations

import pytest

from calibration import MODULES, fast


def test_the_module_is_registered() -> None:
    assert "skew" in MODULES


@pytest.mark.parametrize("n", [10, 20])
def test_skewed_nulls_hold_the_level(n: int) -> None:
    after, scenario = fast(f"skew.lognormal_{n}.after")
    assert after.datasets >= 500 and after.rate <= scenario.bound
    before, _ = fast(f"skew.lognormal_{n}.before")
    assert before.rate > scenario.bound


def test_skewed_nulls_hold_the_level_at_40() -> None:
    after, scenario = fast("skew.lognormal_40.after")
    assert after.datasets >= 500 and after.rate <= scenario.bound


@pytest.mark.parametrize("n", [10, 40])
@pytest.mark.parametrize("direction", ["less", "greater"])
def test_a_median_contrast_holds_the_level_under_skew(n: int, direction: str) -> None:
    """Issue 25 #4: ``estimand: median`` (the exact sign test) keeps the one-sided level
    on both sides of lognormal nulls, where the mean's rule passed 0.149 at n = 10."""
    rate, scenario = fast(f"skew.median_{n}.{direction}")
    assert rate.rate <= scenario.bound
