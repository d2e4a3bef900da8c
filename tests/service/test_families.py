"""Holm and Benjamini–Hochberg against statsmodels, and by hand."""

from __future__ import annotations

import numpy as np
import pytest
from statsmodels.stats.multitest import multipletests

from gate_service.families import adjust, benjamini_hochberg, holm


def test_hand_computed() -> None:
    # m = 4, sorted p: 0.01, 0.02, 0.03, 0.04
    assert holm([0.03, 0.01, 0.04, 0.02]) == pytest.approx([0.06, 0.04, 0.06, 0.06])
    assert benjamini_hochberg([0.03, 0.01, 0.04, 0.02]) == pytest.approx([0.04] * 4)
    assert holm([0.5, 0.6]) == [1.0, 1.0]


@pytest.mark.parametrize("seed", range(20))
@pytest.mark.parametrize(("method", "name"), [("holm", "holm"), ("bh", "fdr_bh")])
def test_against_statsmodels(seed: int, method: str, name: str) -> None:
    rng = np.random.default_rng(seed)
    p = rng.uniform(0, 0.2, size=int(rng.integers(1, 12))).tolist()
    if seed % 3 == 0:
        p[0] = p[-1]  # ties
    expected = multipletests(p, method=name)[1]
    assert adjust(p, method) == pytest.approx(expected.tolist(), abs=1e-12)


def test_unknown_method() -> None:
    with pytest.raises(ValueError, match="family_correction"):
        adjust([0.1], "bonferroni")
