"""Calibration of family-wise decisions: Holm over the p each member's verdict rests on.

A family of null contrasts (every true mean difference is 0): K = 5 claims, each
on its own n iid paired differences d ~ N(0, 1), direction ``nonzero``, in one
Holm family. The counted event is a family-wise false pass: at least one member
whose family-adjusted verdict is ``pass``. Holm promises at most alpha = 0.05.

- ``.after``: the gate (`evaluate_claim`, then `families.family_adjustment` on
  each member's verdict): each member enters with its `decision_p`, for a
  contrast max(p_boot, exact sign-flip p).
- ``.before``: the old rule, Holm over the members' bootstrap p, which at small
  n is far below the sign-flip p that also decides each verdict (with all
  differences of one sign it is 2/(B + 1) while the sign-flip p is 2/2^n), so a
  member that passes on its own passes the family too.

Settings: n = 6 (Holm's smallest adjusted p is 5 x the smallest sign-flip p, 2/64:
0.156, so no member can pass), and n = 8 (5 x 2/256 = 0.039: members can pass).
Each member alone passes a null about 5% of the time (its sign-flip test), so
without the family about 1 - 0.95^5 = 23% of families hold a false pass.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from gate_service.claims import evaluate_claim
from gate_service.verdicts.families import FamilyMember, family_adjustment, holm
from gate_service.verdicts.service import make_verdict
from schemas import ClaimSpec, ExperimentSpec, Verdict

from . import Scenario
from .data import Row, claim_data, claim_spec

ALPHA = 0.05
N_BOOT = 1000
MEMBERS = 5
#: the bound a test asserts: Holm's alpha plus the binomial slack of 300 datasets
BOUND = 0.07

PAIRED = ExperimentSpec.model_validate(
    {
        "name": "calibration.families",
        "description": "paired measures per seed, one arm per family member",
        "unit_keys": ["arm", "seed"],
        "measures": {"a": {"type": "real"}, "b": {"type": "real"}},
    }
)


def _spec(member: int) -> ClaimSpec:
    return claim_spec(
        name=f"member-{member}",
        kind="contrast",
        experiment=PAIRED.name,
        measures=["a", "b"],
        direction="nonzero",
        where={"arm": str(member)},
        n_boot=N_BOOT,
        alpha=ALPHA,
        family="null-contrasts",
        family_correction="holm",
    )


SPECS = [_spec(k) for k in range(MEMBERS)]


def null_family(rng: np.random.Generator, n: int) -> list[FamilyMember]:
    """K members, each evaluated by the gate on its own n null paired differences."""
    members = []
    for k, spec in enumerate(SPECS):
        d = rng.normal(0.0, 1.0, n)
        rows: list[Row] = [
            ({"arm": str(k), "seed": str(i)}, None, {"a": float(di), "b": 0.0}, {})
            for i, di in enumerate(d)
        ]
        evaluation = evaluate_claim(spec, claim_data(PAIRED, rows))
        verdict: Verdict = make_verdict(
            spec, evaluation, version=1, spec_hash="", data_hash="", preregistered=False
        )
        members.append(FamilyMember(spec.name, spec, verdict))
    return members


def false_pass_after(members: list[FamilyMember]) -> bool:
    """The gate's family adjustment passes at least one (null) member."""
    for member in members:
        assert member.verdict is not None
        adjusted = family_adjustment(members, member.spec, member.verdict)
        if adjusted is not None and adjusted.verdict == "pass":
            return True
    return False


def bootstrap_p(verdict: Verdict) -> float | None:
    """The member's bootstrap p: the bootstrap's own (``tests["bootstrap"]["p_bootstrap"]``
    where the reported interval is a t interval), else p_boot, which the old rule read."""
    entry = verdict.tests.get("bootstrap")
    if isinstance(entry, dict) and isinstance(entry.get("p_bootstrap"), float):
        return float(entry["p_bootstrap"])
    return verdict.p_boot


def false_pass_before(members: list[FamilyMember]) -> bool:
    """The old rule: Holm over the bootstrap p; a member's pass survives if its adjusted
    p < alpha (a member without a bootstrap p left out of the family, as it was)."""
    with_p = [(m, bootstrap_p(m.verdict)) for m in members if m.verdict is not None]
    kept = [(m, p) for m, p in with_p if p is not None]
    adjusted = holm([p for _, p in kept])
    return any(
        m.verdict is not None and m.verdict.verdict == "pass" and p < ALPHA
        for (m, _), p in zip(kept, adjusted, strict=True)
    )


def _trial(
    n: int, rule: Callable[[list[FamilyMember]], bool]
) -> Callable[[np.random.Generator], bool]:
    def trial(rng: np.random.Generator) -> bool:
        return rule(null_family(rng, n))

    return trial


SCENARIOS: list[Scenario] = [
    Scenario(
        name=f"families.n{n}.{label}",
        description=f"{MEMBERS} null contrasts of {n} iid pairs in one Holm family, "
        + (
            "the gate's deciding p (max of bootstrap and sign-flip p)"
            if label == "after"
            else "Holm over the bootstrap p (the old rule)"
        )
        + "; counted: a family-wise false pass",
        trial=_trial(n, rule),
        nominal=ALPHA,
        bound=BOUND,
        fast_datasets=300,
    )
    for n in (6, 8)
    for label, rule in (("before", false_pass_before), ("after", false_pass_after))
]
