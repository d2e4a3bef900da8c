"""Verdicts (DESIGN §4, §10): what the gate decided about a claim, and the dashboard.

The fields a claim's evaluation decides are listed once, in `Evaluation`; a
`Verdict` is an Evaluation between the claim's identity (`VerdictIdentity`,
first in the JSON) and its provenance (`VerdictProvenance`, last). A new
evaluated field is one edit here: the evaluator's report, the verdict and the
routes' response models all take it from `Evaluation`.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import ConfigDict, Field

from ._base import WireModel
from .claims import Expect, Scheme

VerdictName = Literal["pass", "fail", "inconclusive", "descriptive", "interim"]
IntervalName = Literal["percentile", "bca", "t", "cluster_t", "cluster_t_and_crossed"]


class BaselineResult(WireModel):
    """One baseline (or check) the claim was compared with."""

    name: str = Field(description="the baseline, e.g. target_prior, class_bit, zero_correlation")
    value: float | None = Field(
        description="the baseline's metric on the same units; null where it does not apply"
    )
    note: str | None = Field(
        default=None, description="why it does not apply, or how it enters the decision"
    )
    gap: float | None = Field(
        default=None,
        description="beats_baseline: the claim's metric minus this baseline's; null where it "
        "does not compete",
    )
    gap_ci: tuple[float, float] | None = Field(
        default=None,
        description="the interval of `gap` (the verdict's interval method, on the decision's "
        "draws); the claim passes only if the interval of the minimum gap over all competing "
        "baselines, which lies below each of these, is above the margin",
    )
    cv: str | None = Field(
        default=None,
        description="how its predictions were cross-validated: leave_one_unit_out or "
        "leave_one_group_out:<key>; null where nothing is fitted",
    )


class MetricValue(WireModel):
    """The claim's own metric at the full data."""

    name: str = Field(description="what is measured, e.g. spearman, mean_difference")
    value: float | None = Field(description="its value; null where undefined")


class BootstrapReport(WireModel):
    """The resampling the interval was computed with."""

    scheme: Scheme = Field(description="iid | cluster | crossed | stratified | shared")
    keys: tuple[str, ...] = Field(description="the keys the scheme resamples by")
    n_boot: int = Field(description="number of bootstrap draws")
    seed: int = Field(description="seed of the draws")
    interval: IntervalName = Field(
        description="the interval reported: percentile or bca (the spec's), t (an iid mean "
        "below the small-n threshold: t with n - 1 df), cluster_t (a cluster scheme: "
        "estimate +- t with G - 1 df times the cluster bootstrap's standard error), or "
        "cluster_t_and_crossed (a one-way cluster scheme on a crossed design: the wider of "
        "cluster_t and the crossed bootstrap's interval)"
    )
    chosen_by: Literal["spec", "design"] | None = Field(
        default=None,
        description="spec: the claim stated the scheme; design: the claim named none and the "
        "scheme is the one its units imply; null on verdicts stored before the rule",
    )
    design: str | None = Field(
        default=None,
        description="the scheme the units imply, with its reason (DESIGN §5)",
    )


class PowerReport(WireModel):
    """The minimum detectable effect of the claim's design at its n."""

    mde: float | None = Field(
        description="minimum detectable effect at the power below, for the claim's own design "
        "(a correlation or correlation difference, a mean difference in outcome units, or a "
        "variance ratio); null where no effect of any size can be detected or it is undefined"
    )
    power: float = Field(default=0.8, description="the power the mde is computed at")
    note: str = Field(description="what the mde is and the assumptions behind it")
    standard_error: float | None = Field(
        default=None,
        description="the standard error of the deciding statistic that the mde is scaled "
        "from: that of the interval that decided (t, cluster t or bootstrap), under the claim's "
        "own scheme; null where the mde is not",
    )


class DecisionP(WireModel):
    """The p-value a claim's verdict rests on: what a family adjusts (one per evaluation)."""

    p: float = Field(
        description="the p-value of the test that decides the verdict; for a claim that needs "
        "several tests to hold, the largest of their p-values"
    )
    test: str = Field(
        description="where p comes from: bootstrap (the interval's p_boot), sign_flip, "
        "within_class, overdispersion; direction or allowance (p = 1) where the claim fails a "
        "condition that is not a test"
    )


class FamilyAdjustment(WireModel):
    """A family-wise adjusted decision, for a claim that names a `family`."""

    name: str = Field(description="the family")
    correction: Literal["holm", "bh"] = Field(description="holm (FWER) or bh (FDR)")
    members: tuple[str, ...] = Field(description="the family's claims, by name")
    p_raw: float | None = Field(
        description="this claim's deciding p-value (its decision_p); null where it has none"
    )
    test: str | None = Field(default=None, description="the test p_raw comes from")
    p_adjusted: float | None = Field(
        description="its adjusted p-value within the family, on alpha's scale (look_alpha)"
    )
    m: int = Field(
        default=0,
        description="how many p-values were adjusted together: every member, one without a "
        "deciding p counted at p = 1",
    )
    without_p: tuple[str, ...] = Field(
        default=(),
        description="members without a deciding p (descriptive, inconclusive, undefined), "
        "counted in m at p = 1 so that the correction does not shrink",
    )
    verdict: VerdictName = Field(
        description="the verdict after adjustment: a pass whose adjusted p >= alpha fails"
    )
    look_alpha: float | None = Field(
        default=None,
        description="the level this member's look was decided at (docs/sequential.md); its "
        "p entered the family as p x alpha / look_alpha, capped at 1 (1 where look_alpha "
        "is 0); null for a verdict that is no look, whose p entered as it is",
    )


class ControlStatus(WireModel):
    """A positive control a claim requires, as it stands now (paper 4.6)."""

    claim: str = Field(description="the control claim's name")
    verdict: VerdictName | None = Field(
        description="its latest verdict as evaluated (the family-adjusted one for a family "
        "member); null where it has none (not registered, or never evaluated)"
    )
    stale: bool = Field(
        default=False, description="its rows or entities have changed since that verdict"
    )
    passed: bool = Field(description="its latest verdict, on current data, is pass")
    status: str = Field(
        description="in words: pass, fail, ..., 'pass, on data that have changed since', "
        "'none: not registered', 'none: never evaluated'"
    )


class ControlPrecondition(WireModel):
    """The claim's positive controls (``requires: [{control: ...}]``) and what they did to
    its verdict: a fail reads inconclusive until every control passes on current data."""

    controls: tuple[ControlStatus, ...] = Field(description="each control, as it stands now")
    met: bool = Field(description="every control passed on current data")
    verdict: VerdictName = Field(
        description="the claim's own verdict as evaluated, before the precondition"
    )
    reason: str = Field(description="the claim's own reason as evaluated")


class SequentialLook(WireModel):
    """The rule a look at growing data was tested under (docs/sequential.md)."""

    rule: Literal["open_ended", "group_sequential", "single", "anytime", "planned"] = Field(
        description="open_ended (no plan, no sequential: look k at 6 alpha/(pi^2 k^2)), "
        "group_sequential (Lan-DeMets spending), single (sequential: {looks: 1}), anytime "
        "(betting confidence sequence), planned (a plan without sequential: one test once "
        "the plan is reached)"
    )
    look: int = Field(description="this look's number, from 1 (evaluations on new data)")
    looks: int | None = Field(description="the planned looks; null where open-ended")
    information_fraction: float | None = Field(
        description="units (or levels) reached / planned, capped at 1; null without a plan"
    )
    spending: str | None = Field(default=None, description="the spending function, if any")
    alpha: float = Field(description="the claim's alpha (two-sided intervals at 1 - alpha)")
    alpha_spent: float = Field(
        description="the one-sided alpha spent up to and including this look"
    )
    look_alpha: float = Field(
        description="the alpha this look's decision used: the interval is at 1 - look_alpha "
        "(two-sided), p < look_alpha; 0 where no crossing is possible at this look"
    )
    boundary: float | None = Field(
        description="the efficacy boundary on the z scale (one-sided nominal level "
        "look_alpha / 2); null where open-ended or anytime"
    )
    futility_boundary: float | None = Field(
        default=None, description="the futility boundary on the z scale, if any"
    )
    final: bool = Field(
        description="the claim is decided: a crossing, futility, or the last look; later data "
        "do not reopen it (a new version of the claim starts new looks)"
    )
    decided_at_look: int | None = Field(
        default=None, description="the look that decided it, where final"
    )
    decision: Literal["pass", "fail"] | None = Field(
        default=None, description="the decided verdict, where final"
    )
    counted: bool = Field(
        default=True,
        description="false where the evaluation added no information (no more units than "
        "the previous look) and so was no look",
    )
    order_digest: str | None = Field(
        default=None,
        description="anytime: a digest of the units' order, so that the next look can check "
        "that its units extend this look's",
    )
    units_seen: int = Field(description="the units (or smallest level count) at this look")
    prior_looks: tuple[float, ...] = Field(
        default=(),
        description="the information fractions (group) or unit counts of the earlier looks",
    )
    note: str = Field(default="", description="how the rule applied at this look")


class Evaluation(WireModel):
    """Every field that a claim's evaluation decides, and nothing else (one list).

    All numbers are finite; undefined values are null.
    """

    verdict: VerdictName = Field(
        description="pass | fail | inconclusive | descriptive | interim (a look before the "
        "plan or the boundary is reached: it neither passes nor fails)"
    )
    reason: str = Field(description="one sentence: why this verdict")
    metric: MetricValue | None = Field(default=None, description="the claim's metric")
    baselines: tuple[BaselineResult, ...] = Field(
        default=(), description="every baseline computed, with its value"
    )
    strongest_baseline: str | None = Field(
        default=None, description="the baseline with the best metric among those that compete"
    )
    estimate: float | None = Field(
        default=None, description="the decided quantity, e.g. claim minus strongest baseline"
    )
    ci: tuple[float, float] | None = Field(
        default=None, description="two-sided bootstrap interval of the estimate"
    )
    ci_level: float = Field(default=0.95, description="the interval's level, 1 - alpha")
    p_boot: float | None = Field(
        default=None,
        description="two-sided p-value of the estimate's null, by the method of the reported "
        "interval (bootstrap.interval): the bootstrap's for percentile and bca, Student t's "
        "for t and cluster_t, the larger of cluster_t's and the crossed bootstrap's for "
        "cluster_t_and_crossed",
    )
    decision_p: DecisionP | None = Field(
        default=None,
        description="the p-value of the test(s) the verdict rests on, which a family adjusts; "
        "null where the verdict rests on none (descriptive, inconclusive)",
    )
    n_units: int = Field(default=0, description="independent units the verdict rests on")
    n_rows: int = Field(default=0, description="stored rows (replicates) behind those units")
    n_clusters: int | None = Field(
        default=None, description="levels of the cluster key(s) or strata; null for iid"
    )
    unit: tuple[str, ...] = Field(default=(), description="the keys of one independent unit")
    unit_exception: str | None = Field(
        default=None, description="the stated reason for a unit other than the experiment's"
    )
    scheme_exception: str | None = Field(
        default=None,
        description="the stated reason for a bootstrap scheme weaker than the design's",
    )
    bootstrap: BootstrapReport | None = Field(
        default=None, description="the resampling scheme of the interval"
    )
    tests: dict[str, Any] = Field(
        default_factory=dict,
        description="the tests run, by name (t, sign_flip, overdispersion, anova, homogeneity, "
        "within_class, bootstrap, ...), with their statistics and p-values",
    )
    power: PowerReport | None = Field(
        default=None, description="minimum detectable effect at this n"
    )
    warnings: tuple[str, ...] = Field(
        default=(),
        description="problems of the claim's design the gate worked around, e.g. a one-way "
        "cluster bootstrap on a crossed design (and what to declare instead)",
    )
    sequential: SequentialLook | None = Field(
        default=None,
        exclude_if=lambda value: value is None,
        description="the look this evaluation was and the rule it was tested under; absent "
        "in a verdict stored before looks were counted",
    )


class VerdictIdentity(WireModel):
    """Which claim a verdict is about (the first fields of a Verdict)."""

    claim: str = Field(description="the claim's name")
    claim_version: int = Field(description="the version of the claim's spec, from 1")
    kind: str = Field(description="the claim's kind, e.g. beats_baseline")
    experiment: str | None = Field(
        default=None,
        description="the experiment the claim is evaluated on; null only in a verdict stored "
        "before this field existed and served as stored",
    )
    hypothesis: str | None = Field(
        default=None,
        description="the claim in words, as its spec states it (empty when the spec has none); "
        "null only in a verdict stored before this field existed and served as stored",
    )


class VerdictProvenance(WireModel):
    """What a verdict was computed from and when (the last fields of a Verdict)."""

    family: FamilyAdjustment | None = Field(
        default=None, description="the family-adjusted decision, for a claim in a family"
    )
    control: ControlPrecondition | None = Field(
        default=None,
        description="for a claim that requires positive controls: where they stand now and "
        "the verdict before them (a fail reads inconclusive until they pass); never stored",
    )
    expect: Expect | None = Field(
        default=None, description="the verdict the claim file expects (gate check)"
    )
    spec_hash: str = Field(description="sha256 of the claim's spec")
    data_hash: str = Field(description="sha256 of the collapsed unit table it used")
    gate_version: str = Field(description="the gate's version that computed it")
    evaluated_at: str = Field(description="when it was computed (ISO 8601, UTC)")
    preregistered: bool = Field(
        default=False, description="the claim was registered before any of its data existed"
    )
    stale: bool = Field(
        default=False, description="rows or entities it used have changed since"
    )


class Verdict(VerdictProvenance, Evaluation, VerdictIdentity):
    """A claim's verdict: identity, then the `Evaluation`, then provenance."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "claim": "same-body-beats-cross-body",
                    "claim_version": 1,
                    "kind": "contrast",
                    "experiment": "embodiment.samebody.v1",
                    "hypothesis": "same-body transfer beats cross-body transfer",
                    "verdict": "pass",
                    "reason": "mean paired difference +0.067, 95% CI [+0.041, +0.093] "
                    "excludes 0",
                    "metric": {"name": "mean_difference", "value": 0.067},
                    "baselines": [],
                    "strongest_baseline": None,
                    "estimate": 0.067,
                    "ci": [0.041, 0.093],
                    "ci_level": 0.95,
                    "p_boot": 0.0002,
                    "n_units": 10,
                    "n_rows": 10,
                    "n_clusters": None,
                    "unit": ["seed"],
                    "unit_exception": None,
                    "bootstrap": {
                        "scheme": "iid",
                        "keys": [],
                        "n_boot": 10000,
                        "seed": 0,
                        "interval": "percentile",
                    },
                    "tests": {"t": {"statistic": 5.12, "df": 9, "p": 0.00063}},
                    "power": {"mde": 0.031, "power": 0.8, "note": "minimum detectable effect"},
                    "family": None,
                    "control": None,
                    "expect": None,
                    "spec_hash": "sha256:...",
                    "data_hash": "sha256:...",
                    "gate_version": "0.1.0",
                    "evaluated_at": "2026-12-13T00:00:00Z",
                    "preregistered": False,
                    "stale": False,
                }
            ]
        }
    )


class DashboardSummary(WireModel):
    """Counts over the latest verdict of every claim."""

    model_config = ConfigDict(serialize_by_alias=True, validate_by_name=True)

    passed: int = Field(alias="pass", description="verdicts that pass")
    fail: int = Field(description="verdicts that fail")
    inconclusive: int = Field(description="inconclusive verdicts")
    descriptive: int = Field(description="descriptive verdicts (variance components)")
    interim: int = Field(default=0, description="interim verdicts (before the plan or boundary)")
    stale: int = Field(description="verdicts whose rows or entities have changed since")
    unevaluated: tuple[str, ...] = Field(
        description="claims with no verdict yet (preregistered, awaiting data)"
    )


class Dashboard(WireModel):
    """``GET /verdicts``: the latest verdict of every claim, and a summary."""

    verdicts: tuple[Verdict, ...] = Field(
        description="the latest verdict of every evaluated claim, by claim name, with its "
        "staleness and family adjustment as of now"
    )
    summary: DashboardSummary = Field(description="counts by verdict")
