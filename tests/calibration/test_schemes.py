"""The scheme the design chooses, on simulated nulls (issue 25 #3, #4, #5).

Each test runs the new rule (``after``) and asserts its false-pass rate is within
the bound, and the old rule (``before``) and asserts it is not. The ``after``
scenarios fail on the code before the design rule (checked: there a claim that
names no scheme was iid, and a one-way cluster on 4 sources ran unwarned).
"""

from __future__ import annotations

from calibration import MODULES, fast


def test_the_module_is_registered() -> None:
    assert "schemes" in MODULES


def _before_and_after(setting: str) -> None:
    after, scenario = fast(f"schemes.{setting}.after")
    assert after.datasets >= 500 and after.rate <= scenario.bound
    before, _ = fast(f"schemes.{setting}.before")
    assert before.rate > scenario.bound


def test_pairs_with_a_body_effect_in_both_roles_are_shared_7_bodies() -> None:
    # the old crossed rule's 0.075-0.085 at 7 bodies is near the bound: only the gate's
    # rate is asserted here (10 bodies shows the old rule over it)
    after, scenario = fast("schemes.dyadic_7.after")
    assert after.datasets >= 500 and after.rate <= scenario.bound


def test_pairs_with_a_body_effect_in_both_roles_are_shared_10_bodies() -> None:
    _before_and_after("dyadic_10")


def test_a_claim_naming_no_scheme_on_pairs_is_not_iid() -> None:
    _before_and_after("no_scheme_12")


def test_four_sources_are_too_few_for_any_scheme() -> None:
    before, scenario = fast("schemes.few_sources.before")
    assert before.rate > scenario.bound
    for rule in ("after", "design"):
        rate, _ = fast(f"schemes.few_sources.{rule}")
        assert rate.hits == 0  # refused (stated cluster) or inconclusive (the design's crossed)
