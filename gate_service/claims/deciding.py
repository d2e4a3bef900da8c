"""The p-value a claim's verdict rests on (`Evaluation.decision_p`), from its kind and tests.

One function, `decision_p`, run on every finished evaluation: a family of
claims (`gate_service.verdicts.families`) adjusts exactly this p, so a family can only
pass a member on the test that decided the member's own verdict.

By kind (DESIGN §6; each kind's pass rule is in its module):
- contrast: the bootstrap interval AND the sign-flip test must hold, so
  p = max(p_boot, sign-flip p) (the intersection–union p); with ``estimand:
  median``, the sign test's p;
- association: the bootstrap interval, p = p_boot, and where a permutation test
  must hold too (iid units, or a binary outcome) the larger of p_boot and its p on
  the two-sided scale (``p_decision``);
- best_of: the Bonferroni p (p_boot), and on iid units the larger of it and the refit
  permutation p of the selection on the two-sided scale (``p_decision``);
- beats_baseline: the bootstrap interval, p = p_boot; a
  beats_baseline that lists ``within_class`` also needs the within-class
  interval above 0, so p = max(p_boot, its p_boot) where that interval exists;
- flatness: the interval of the mean within-curve Spearman (p_boot), and at
  most `allowance` of the curves flat;
- overdispersion: the chi-square p;
- variance_components: none (descriptive).

The bootstrap and sign-flip p-values are two-sided; a directional claim also
needs its estimate on the claimed side. Where a claim fails a condition that
is not a test (the wrong side, too many flat curves, or any other rule of its
kind while every test rejects), p = 1: no evidence for the claim, so its
member of a family can never lower the others' adjusted p. A verdict that
rests on no test (inconclusive, descriptive) has no decision_p.
"""

from __future__ import annotations

from typing import Any

from schemas.claims import ClaimBase
from schemas.verdicts import DecisionP, Evaluation

from .base import finite

#: kinds whose verdict rests on a bootstrap interval (its p_boot)
INTERVAL_KINDS = ("association", "beats_baseline", "best_of", "contrast", "flatness")


def _p(entry: Any) -> float | None:
    if isinstance(entry, dict):
        value = entry.get("p", entry.get("p_boot"))
        if isinstance(value, int | float) and not isinstance(value, bool):
            return finite(value)
    return None


def _on_claimed_side(spec: ClaimBase, kind: str, estimate: float) -> bool:
    """Whether the estimate lies on the side of its null that the claim states."""
    if kind == "beats_baseline":
        return estimate > float(getattr(spec, "margin", 0.0))
    if kind == "flatness":
        return estimate > 0.0
    direction = getattr(spec, "direction", "nonzero")
    if direction in ("positive", "greater"):
        return estimate > 0.0
    if direction in ("negative", "less"):
        return estimate < 0.0
    return estimate != 0.0


def _interval_parts(
    spec: ClaimBase, kind: str, evaluation: Evaluation
) -> list[tuple[str, float | None]] | DecisionP:
    """The (test, p) pairs that must all reject, or the p = 1 of a failed condition."""
    assert evaluation.p_boot is not None and evaluation.estimate is not None
    tests = evaluation.tests
    if not _on_claimed_side(spec, kind, evaluation.estimate):
        return DecisionP(p=1.0, test="direction")
    parts: list[tuple[str, float | None]] = [("bootstrap", evaluation.p_boot)]
    if kind == "contrast":
        parts.append(("sign_flip", _p(tests.get("sign_flip"))))
    permutation = tests.get("permutation")
    if (
        kind in ("association", "best_of")
        and isinstance(permutation, dict)
        and "p_decision" in permutation
    ):
        parts.append(("permutation", finite(permutation["p_decision"])))
    if kind == "beats_baseline" and "within_class" in getattr(spec, "baselines", ()):
        within = tests.get("within_class")
        if isinstance(within, dict) and within.get("ci") is not None:
            metric = finite(within.get("metric"))
            if metric is None or metric <= 0.0:
                return DecisionP(p=1.0, test="within_class")
            parts.append(("within_class", _p(within)))
    if kind == "flatness":
        flat = tests.get("flatness")
        if isinstance(flat, dict):
            fraction, allowance = flat.get("fraction_flat"), flat.get("allowance")
            if fraction is not None and allowance is not None and fraction > allowance + 1e-12:
                return DecisionP(p=1.0, test="allowance")
    return parts


def decision_p(spec: ClaimBase, evaluation: Evaluation) -> DecisionP | None:
    """The p of the test(s) `evaluation`'s verdict rests on; None where it rests on none."""
    if evaluation.verdict not in ("pass", "fail"):
        return None
    kind: str = getattr(spec, "kind")  # noqa: B009 - ClaimBase itself declares no kind
    if kind == "overdispersion":
        p = _p(evaluation.tests.get("overdispersion"))
        chosen = None if p is None else DecisionP(p=p, test="overdispersion")
    elif kind == "contrast" and "sign_test" in evaluation.tests:  # estimand: median
        p = _p(evaluation.tests["sign_test"])
        if p is None or evaluation.estimate is None:
            return None
        if not _on_claimed_side(spec, kind, evaluation.estimate):
            return DecisionP(p=1.0, test="direction")
        chosen = DecisionP(p=p, test="sign_test")
    elif kind in INTERVAL_KINDS:
        if evaluation.p_boot is None or evaluation.estimate is None:
            return None
        parts = _interval_parts(spec, kind, evaluation)
        if isinstance(parts, DecisionP):
            return parts
        if any(p is None for _, p in parts):
            return None
        # the largest p binds (max keeps the first of equal values: the bootstrap)
        test, p = max(parts, key=lambda part: part[1] or 0.0)
        assert p is not None
        chosen = DecisionP(p=p, test=test)
    else:
        return None
    if chosen is not None and evaluation.verdict == "fail" and chosen.p < spec.alpha:
        # every test rejects, yet the kind's rule failed the claim: a condition that is no test
        return DecisionP(p=1.0, test="condition")
    return chosen
