"""``gate demo``'s pieces that need no simulation: finding the committed data, and the
summary line (the whole demo on data/ runs in tests/web/test_demo_serve.py)."""

from __future__ import annotations

from pathlib import Path

from gate_service.cli.demo import _summary, committed_data
from tests.utils.paths import REPO


def test_the_committed_data_of_a_checkout_are_found(tmp_path: Path) -> None:
    assert committed_data(REPO / "data") == REPO / "data"
    assert committed_data(tmp_path) is None  # a wheel install: the smoke plan instead


def test_the_summary_counts_verdicts_and_refusals() -> None:
    verdicts = [{"verdict": "fail"}, {"verdict": "pass"}, {"verdict": "fail"}]
    claims = [{"name": str(i)} for i in range(4)]
    assert _summary(verdicts, claims, 61.4) == (
        "gate demo: 4 claims in 61 s: 2 fail, 1 pass, 1 refused as expected"
    )
