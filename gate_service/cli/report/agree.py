"""The rule that decides whether our value agrees with the paper's (an entry's ``agree``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .sources import Ours
from .values import Paper

__all__ = ["AGREE", "DIFFERS", "NOT_RUN", "agreement", "rule_text"]

AGREE, DIFFERS, NOT_RUN = "agree", "differs", "not run"


def agreement(rule: Mapping[str, Any], paper: Paper, ours: Ours) -> tuple[str, str]:
    """``(agree | differs | not run, what failed)`` for one entry under its ``rule``.

    Every condition the rule states must hold: ``verdict: same`` (our verdict is the
    paper's), ``value`` (``in_interval``: the paper's value inside our interval;
    ``within``: |ours - paper| <= ``tolerance``, or <= ``rel_tolerance`` x |paper|;
    ``in_interval_or_within``: either; ``equal``; ``same_side``: both on the same side of
    ``threshold``), ``n: equal`` (the same number of units), ``interval: zero_same`` (our
    interval contains 0 exactly when the paper's does), ``ours_above`` / ``ours_below``
    (our value beyond a bound).
    """
    if not ours.ran:
        return NOT_RUN, ""
    failed: list[str] = []
    if rule.get("verdict") == "same" and ours.verdict != paper.verdict:
        failed.append(f"verdict {ours.verdict or 'none'}, the paper's {paper.verdict}")
    value_rule = rule.get("value")
    bounded = value_rule or "ours_above" in rule or "ours_below" in rule
    if bounded and ours.value is None:
        failed.append("no value")
    elif value_rule and paper.value is not None and ours.value is not None:
        if not _value_agrees(value_rule, rule, paper.value, ours):
            failed.append(_value_text(value_rule, rule))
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
    return (DIFFERS, "; ".join(failed)) if failed else (AGREE, "")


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
