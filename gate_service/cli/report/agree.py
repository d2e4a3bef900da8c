"""The rule that decides whether our value agrees with the paper's (an entry's ``agree``).

Besides the conditions an entry states, every entry is held to four rules (issue 26):

- **the same verdict**: where the paper gives a verdict, agreement needs ours to be it;
- **no opposite sign**: where both values are nonzero and of opposite signs, they differ
  (unless the paper's sign is not readable from its text: ``paper.sign_unknown``);
- **the null the paper's interval excludes, ours excludes**: where the paper's interval
  excludes 0, ours must exclude it too, on the same side;
- **a fail needs its control**: an agreement on ``fail`` counts only when the claim's
  positive control passed (`Ours.control_met`); otherwise the entry reads
  `NO_VERDICT`, "no verdict: control not passed".

An agreement that says little is labelled (`trivial`): "both near 0" where both values lie
within `NEAR_ZERO` of 0, "both intervals contain 0", or the entry's own ``trivial`` text
(an agreement by construction). A number that appears in several entries has one status
wherever it appears (`.markdown`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .sources import Ours
from .values import Paper

__all__ = [
    "AGREE",
    "DIFFERS",
    "NEAR_ZERO",
    "NOT_RUN",
    "NO_VERDICT",
    "agreement",
    "rule_text",
    "trivial",
]

AGREE, DIFFERS, NOT_RUN = "agree", "differs", "not run"
NO_VERDICT = "no verdict: control not passed"
#: |value| below which a paper's and our value both read "near 0" (a correlation, a gain
#: or a difference of success rates: below the resolution of any claim here)
NEAR_ZERO = 0.05


def agreement(rule: Mapping[str, Any], paper: Paper, ours: Ours) -> tuple[str, str]:
    """``(agree | differs | no verdict | not run, what failed)`` for one entry.

    Every condition the rule states must hold: ``verdict: same`` (our verdict is the
    paper's; implied wherever the paper gives one), ``value`` (``in_interval``: the
    paper's value inside our interval; ``within``: |ours - paper| <= ``tolerance``, or <=
    ``rel_tolerance`` x |paper|; ``in_interval_or_within``: either; ``equal``;
    ``same_side``: both on the same side of ``threshold``), ``n: equal`` (the same number
    of units), ``interval: zero_same`` (our interval contains 0 exactly when the paper's
    does), ``ours_above`` / ``ours_below`` (our value beyond a bound); and the module's
    rules. The verdict compared is ours as evaluated, before the control precondition: a
    fail that agrees but whose control has not passed is `NO_VERDICT`.
    """
    if not ours.ran:
        return NOT_RUN, ""
    failed: list[str] = []
    blocked = False
    if rule.get("verdict") == "same" or paper.verdict is not None:
        evaluated = ours.evaluated_verdict or ours.verdict
        if evaluated != paper.verdict:
            failed.append(f"verdict {evaluated or 'none'}, the paper's {paper.verdict or 'none'}")
        elif evaluated == "fail" and ours.control_met is False:
            blocked = True
    value_rule = rule.get("value")
    bounded = value_rule or "ours_above" in rule or "ours_below" in rule
    if bounded and ours.value is None:
        failed.append("no value")
    elif value_rule and paper.value is not None and ours.value is not None:
        if not _value_agrees(value_rule, rule, paper.value, ours):
            failed.append(_value_text(value_rule, rule))
    if (
        paper.value is not None
        and ours.value is not None
        and not paper.sign_unknown
        and paper.value * ours.value < 0
    ):
        failed.append("opposite signs")
    if paper.ci is not None and not paper.ci[0] <= 0.0 <= paper.ci[1]:
        if ours.ci is None:
            failed.append("the paper's interval excludes 0; we have no interval")
        elif ours.ci[0] <= 0.0 <= ours.ci[1]:
            failed.append("the paper's interval excludes 0, ours does not")
        elif (ours.ci[0] > 0.0) != (paper.ci[0] > 0.0):
            failed.append("the intervals exclude 0 on opposite sides")
    if ours.value is not None:
        if "ours_above" in rule and not ours.value > float(rule["ours_above"]):
            failed.append(f"ours not above {rule['ours_above']:g}")
        if "ours_below" in rule and not ours.value < float(rule["ours_below"]):
            failed.append(f"ours not below {rule['ours_below']:g}")
    if rule.get("n") == "equal" and ours.n_units != paper.n:
        failed.append(f"{ours.n_units} units, the paper's {paper.n}")
    if rule.get("interval") == "zero_same":
        if ours.ci is None or paper.ci is None:
            failed.append("no interval")
        elif (ours.ci[0] <= 0.0 <= ours.ci[1]) != (paper.ci[0] <= 0.0 <= paper.ci[1]):
            failed.append("our interval and the paper's differ on containing 0")
    if failed:
        return DIFFERS, "; ".join(failed)
    if blocked:
        return NO_VERDICT, ours.control_text or "the claim's positive control has not passed"
    return AGREE, ""


def trivial(rule: Mapping[str, Any], paper: Paper, ours: Ours, stated: str | None) -> str | None:
    """Why an agreement says little, or None: the entry's own ``trivial`` text (`stated`),
    "both near 0" (both values within `NEAR_ZERO` of 0, where the rule compares them with
    an interval or a tolerance of at least `NEAR_ZERO`), or "both intervals contain 0"."""
    if stated:
        return stated
    value_rule = rule.get("value")
    # an interval, or a tolerance no finer than the band: a match near 0 then says little
    compared = value_rule in ("in_interval", "in_interval_or_within") or (
        value_rule == "within" and float(rule.get("tolerance", 0.0)) >= NEAR_ZERO
    )
    if (
        compared
        and paper.value is not None
        and ours.value is not None
        and abs(paper.value) < NEAR_ZERO
        and abs(ours.value) < NEAR_ZERO
    ):
        return "both near 0"
    if (
        paper.ci is not None
        and ours.ci is not None
        and paper.ci[0] <= 0.0 <= paper.ci[1]
        and ours.ci[0] <= 0.0 <= ours.ci[1]
    ):
        return "both intervals contain 0"
    return None


def _within(rule: Mapping[str, Any], paper: float, ours: float) -> bool:
    if "rel_tolerance" in rule:
        return abs(ours - paper) <= float(rule["rel_tolerance"]) * abs(paper) + 1e-12
    return abs(ours - paper) <= float(rule.get("tolerance", 0.0)) + 1e-12


def _value_agrees(value_rule: str, rule: Mapping[str, Any], paper: float, ours: Ours) -> bool:
    assert ours.value is not None
    inside = ours.ci is not None and ours.ci[0] <= paper <= ours.ci[1]
    if value_rule == "in_interval":
        return inside
    if value_rule == "within":
        return _within(rule, paper, ours.value)
    if value_rule == "in_interval_or_within":
        return inside or _within(rule, paper, ours.value)
    if value_rule == "equal":
        return ours.value == paper
    threshold = float(rule["threshold"])
    return (ours.value > threshold) == (paper > threshold)


def _value_text(value_rule: str, rule: Mapping[str, Any]) -> str:
    tol = (
        f"{rule['rel_tolerance']:g} relative"
        if "rel_tolerance" in rule
        else f"{rule.get('tolerance', 0):g}"
    )
    return {
        "in_interval": "the paper's value is outside our interval",
        "within": f"more than {tol} apart",
        "in_interval_or_within": f"the paper's value is outside our interval and more than "
        f"{tol} away",
        "equal": "not equal",
        "same_side": f"on opposite sides of {rule.get('threshold')}",
    }[value_rule]


def rule_text(rule: Mapping[str, Any]) -> str:
    """The rule in words, for the report's column."""
    parts = []
    if rule.get("verdict") == "same":
        parts.append("same verdict")
    value_rule = rule.get("value")
    if value_rule:
        tol = (
            f"{rule['rel_tolerance']:g}x the paper's"
            if "rel_tolerance" in rule
            else f"{rule.get('tolerance', 0):g}"
        )
        parts.append(
            {
                "in_interval": "paper in our CI",
                "within": f"within {tol}",
                "in_interval_or_within": f"paper in our CI or within {tol}",
                "equal": "equal value",
                "same_side": f"same side of {rule.get('threshold')}",
            }[value_rule]
        )
    if rule.get("n") == "equal":
        parts.append("same n")
    if rule.get("interval") == "zero_same":
        parts.append("both CIs contain 0 or neither")
    if "ours_above" in rule:
        parts.append(f"ours > {rule['ours_above']:g}")
    if "ours_below" in rule:
        parts.append(f"ours < {rule['ours_below']:g}")
    return ", ".join(parts) or "shown only"
