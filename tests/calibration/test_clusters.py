"""Cluster intervals on simulated nulls: few clusters, and one-way clusters on a crossing.

Each test runs the gate's scenario (``after``) and asserts its false-pass rate is
within the bound, and runs the old rule (``before``) and asserts it is not: the
test fails on the code before the cluster t interval and the crossed guard.
"""

from __future__ import annotations

import pytest

from calibration import MODULES, fast


def test_the_module_is_registered() -> None:
    assert "clusters" in MODULES


def _crossed(setting: str) -> None:
    after, scenario = fast(f"clusters.{setting}.after")
    assert after.datasets >= 300 and after.rate <= scenario.bound
    # the old percentile rule, and a one-way cluster t alone, both over-pass
    before, _ = fast(f"clusters.{setting}.before")
    assert before.rate > scenario.bound
    cluster_t, _ = fast(f"clusters.{setting}.cluster_t")
    assert cluster_t.rate > scenario.bound


def test_one_way_cluster_on_crossed_pairs_holds_the_level() -> None:
    _crossed("crossed_by_target_12")


@pytest.mark.slow
def test_one_way_cluster_on_812_crossed_pairs_holds_the_level() -> None:
    _crossed("crossed_by_target")


def test_seven_clusters_hold_the_level() -> None:
    after, scenario = fast("clusters.seven_clusters.after")
    assert after.datasets >= 300 and after.rate <= scenario.bound
    before, _ = fast("clusters.seven_clusters.before")
    assert before.rate > scenario.bound


def test_five_clusters_the_minimum_hold_the_level() -> None:
    after, scenario = fast("clusters.five_clusters.after")
    assert after.datasets >= 300 and after.rate <= scenario.bound
