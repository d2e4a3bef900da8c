"""Holm and Benjamini–Hochberg against statsmodels and by hand; a family's verdicts."""

from __future__ import annotations

import numpy as np
import pytest
from statsmodels.stats.multitest import multipletests

from gate_service.families import (
    FamilyMember,
    adjust,
    benjamini_hochberg,
    family_adjustment,
    holm,
    primary_p,
)
from schemas import ClaimEnvelope, ClaimSpec, Verdict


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


def _spec(name: str, **fields: object) -> ClaimSpec:
    body = {"name": name, "kind": "contrast", "experiment": "e", "measures": ["a", "b"], **fields}
    return ClaimEnvelope.model_validate({"claim": body}).claim


def _verdict(
    name: str, outcome: str, p: float | None, tests: dict[str, object] | None = None
) -> Verdict:
    return Verdict(
        claim=name,
        claim_version=1,
        kind="contrast",
        verdict=outcome,  # type: ignore[arg-type]
        reason="r",
        p_boot=p,
        tests=tests or {},
        spec_hash="h",
        data_hash="d",
        gate_version="0",
        evaluated_at="t",
    )


def test_primary_p() -> None:
    assert primary_p(_verdict("a", "pass", 0.01)) == 0.01
    assert primary_p(_verdict("a", "pass", None, {"overdispersion": {"p": 0.2}})) == 0.2
    assert primary_p(_verdict("a", "pass", None, {"anova": {"p": 1}})) == 1.0
    assert primary_p(_verdict("a", "descriptive", None, {"anova": {"p": None}})) is None


def test_family_adjustment_by_hand() -> None:
    family = {"family": "paper", "family_correction": "holm"}
    a, b, c = _spec("a", **family), _spec("b", **family), _spec("c")
    claims = [
        FamilyMember("a", a, _verdict("a", "pass", 0.02)),
        FamilyMember("b", b, _verdict("b", "pass", 0.04)),
        FamilyMember("c", c, _verdict("c", "pass", 0.001)),  # no family: not a member
        FamilyMember("d", _spec("d", **family), None),  # no verdict yet: not a member
    ]
    # Holm over (0.02, 0.04): 0.04 and 0.04; both pass at alpha 0.05
    first = family_adjustment(claims, a, _verdict("a", "pass", 0.02))
    assert first is not None
    assert (first.members, first.p_raw, first.verdict) == (("a", "b"), 0.02, "pass")
    assert first.p_adjusted == pytest.approx(0.04)
    assert family_adjustment(claims, c, _verdict("c", "pass", 0.001)) is None
    # a new member evaluated now joins the family: Holm over (0.02, 0.04, 0.03) = 0.06 for a
    e = _spec("e", **family)
    joined = family_adjustment(claims, e, _verdict("e", "pass", 0.03))
    assert joined is not None and joined.members == ("a", "b", "e")
    assert joined.p_adjusted == pytest.approx(0.06) and joined.verdict == "fail"
    as_bh = _spec("a", family="paper", family_correction="bh")
    bh = family_adjustment(claims, as_bh, _verdict("a", "pass", 0.02))
    assert bh is not None and bh.correction == "bh" and bh.p_adjusted == pytest.approx(0.04)
