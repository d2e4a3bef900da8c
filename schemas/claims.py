"""Claim specifications (a discriminated union on ``kind``) and the registry's answers.

See DESIGN §4 and §6; verdicts are in `schemas.verdicts`.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AllowInfNan, Field, StrictBool, StrictInt, StringConstraints, model_validator
from pydantic.types import Strict

from ._base import Name, WireModel

#: Bounds of a claim's `where` (gate check states them too): keys, values per key, text.
MAX_WHERE_KEYS, MAX_WHERE_VALUES, MAX_WHERE_STRING = 64, 1_000, 256
WhereScalar = (
    StrictBool
    | StrictInt
    | Annotated[float, Strict(), AllowInfNan(False)]
    | Annotated[str, StringConstraints(max_length=MAX_WHERE_STRING)]
    | None
)
#: A value to keep, or a flat list of values to keep (never nested).
WhereValue = WhereScalar | Annotated[list[WhereScalar], Field(max_length=MAX_WHERE_VALUES)]

Scheme = Literal["iid", "cluster", "crossed", "stratified", "shared"]
Metric = Literal["spearman", "pearson"]
Baseline = Literal["target_prior", "scratch_only", "class_bit", "within_class"]
#: ``refused``: gate check expects POST /claims to refuse the claim (422) and prints why.
Expect = Literal["pass", "fail", "inconclusive", "descriptive", "interim", "refused"]
FeatureSet = Literal["pair_difference", "target", "source"]
ModelName = Literal["ridge", "knn", "random_forest", "gradient_boosting"]

#: The smallest significance level: 1e-4 leaves 50 draws in each tail at the most draws
#: (1,000,000); NaN, infinities and tinier levels (1e-300) give intervals of no meaning.
MIN_ALPHA = 1e-4
#: A margin compares two correlations, whose difference lies in [-2, 2].
MAX_MARGIN = 2.0
#: The range of flat_range: positive, above float rounding, and finite.
MIN_FLAT_RANGE, MAX_FLAT_RANGE = 1e-9, 1e9


class BootstrapSpec(WireModel):
    """How the bootstrap resamples the independent units (DESIGN §5)."""

    scheme: Scheme | None = Field(
        default=None,
        description="null (the default): the scheme the experiment's units imply (DESIGN §5: "
        "ordered pairs over one entity set -> shared, two roles over different sets -> "
        "crossed, several units per entity -> cluster by it, else iid); or "
        "iid | cluster (by one key) | crossed (two keys, e.g. source and target) | "
        "stratified (within the levels of one key) | shared (two keys whose levels come from "
        "one set, e.g. source and target morphologies: one multiplicity per level, a unit "
        "weighted by the product of its two levels')",
    )
    keys: tuple[Name, ...] = Field(
        default=(),
        description="the scheme's keys: 0 for iid or no scheme, 1 for cluster/stratified, 2 for "
        "crossed/shared",
    )
    interval: Literal["percentile", "bca"] = Field(
        default="percentile", description="percentile or bca interval"
    )

    @model_validator(mode="after")
    def _keys_match_scheme(self) -> BootstrapSpec:
        need = {None: 0, "iid": 0, "cluster": 1, "crossed": 2, "stratified": 1, "shared": 2}[
            self.scheme
        ]
        if len(self.keys) != need:
            raise ValueError(
                f"bootstrap.keys: scheme {self.scheme!r} needs exactly {need} key(s), "
                f"got {list(self.keys)}"
            )
        return self


class LeaveOneGroupOut(WireModel):
    """Cross-validation that holds out every unit of one level of a key together."""

    leave_one_group_out: Name = Field(description="the key whose levels are the folds")


class CovariatePredictor(WireModel):
    """A covariate read as the prediction (no fitting)."""

    covariate: Name = Field(description="a real or bool covariate")
    sign: Literal[-1, 1] = Field(default=1, description="-1 when smaller values predict more")


class ModelPredictor(WireModel):
    """A scikit-learn model fitted on features, with its cross-validation."""

    model: ModelName = Field(description="ridge | knn | random_forest | gradient_boosting")
    features: FeatureSet | tuple[Name, ...] = Field(
        default="pair_difference",
        description="pair_difference | target | source (entity features), or a list of "
        "covariates and 'key.feature' names",
    )
    cv: Literal["leave_one_unit_out"] | LeaveOneGroupOut = Field(
        default="leave_one_unit_out",
        description="leave_one_unit_out, or {leave_one_group_out: <key>}",
    )


class XSpec(WireModel):
    """The x of an association: a covariate or a measure of the same unit."""

    covariate: Name | None = Field(default=None, description="a real or bool covariate")
    measure: Name | None = Field(default=None, description="another measure of the unit")

    @model_validator(mode="after")
    def _exactly_one(self) -> XSpec:
        if (self.covariate is None) == (self.measure is None):
            raise ValueError("x: give exactly one of covariate or measure")
        return self


class VolumeControl(WireModel):
    """The budget a diversity contrast must hold equal between its arms."""

    budget: Name = Field(description="the measure or covariate holding each arm's budget")


class ControlRequirement(WireModel):
    """A positive control that a claim's negative rests on (paper 4.6, DESIGN §5)."""

    control: Name = Field(
        description="the name of a claim whose pass shows the assay can detect the effect: "
        "until its latest verdict on current data is pass, a fail of this claim reads "
        "inconclusive (a pass is unaffected)"
    )


#: One guard of ``requires``: morphology_varies, or a positive control {control: <claim>}.
Requirement = Literal["morphology_varies"] | ControlRequirement


#: The most looks a group-sequential claim may plan, and the most units a plan may name.
MAX_LOOKS, MAX_PLANNED_UNITS = 100, 10_000_000
SpendingName = Literal["obrien_fleming", "pocock"]


class PlanSpec(WireModel):
    """The planned size of a claim's data (docs/sequential.md): before it is reached an
    evaluation is ``interim``; the information fraction of a look is the share reached."""

    units: int | None = Field(
        default=None,
        ge=2,
        le=MAX_PLANNED_UNITS,
        description="the planned number of independent units (the claim's own: pairs for a "
        "contrast by levels)",
    )
    per_key: dict[Name, Annotated[int, Field(ge=2, le=MAX_PLANNED_UNITS)]] | None = Field(
        default=None,
        min_length=1,
        max_length=2,
        description="the planned number of levels of one or two keys, e.g. {target: 7, "
        "source: 6}; the information fraction is the smallest share reached",
    )

    @model_validator(mode="after")
    def _exactly_one(self) -> PlanSpec:
        if (self.units is None) == (self.per_key is None):
            raise ValueError("plan: give exactly one of units or per_key")
        return self


class FutilitySpec(WireModel):
    """Non-binding beta-spending futility: a look below the lower boundary fails, final."""

    beta: float = Field(
        default=0.2,
        ge=0.01,
        le=0.5,
        allow_inf_nan=False,
        description="the type II error spent, at the drift where the single test has "
        "power 1 - beta",
    )
    spending: SpendingName = Field(
        default="obrien_fleming", description="obrien_fleming | pocock: how beta is spent"
    )


class SequentialSpec(WireModel):
    """How looks at growing data are tested (docs/sequential.md)."""

    method: Literal["group", "anytime"] = Field(
        default="group",
        description="group: Lan-DeMets alpha spending over `looks`; anytime: a betting "
        "confidence sequence (a contrast of outcomes in [0, 1]), valid at any stopping time",
    )
    looks: int | None = Field(
        default=None,
        ge=1,
        le=MAX_LOOKS,
        description="group: the planned number of looks, 1 for a single test on data "
        "declared complete",
    )
    spending: SpendingName = Field(
        default="obrien_fleming", description="group: obrien_fleming | pocock (Lan-DeMets)"
    )
    futility: FutilitySpec | None = Field(
        default=None, description="group: optional beta-spending futility"
    )

    @model_validator(mode="after")
    def _method_fields(self) -> SequentialSpec:
        if self.method == "group" and self.looks is None:
            raise ValueError("sequential.looks: a group-sequential claim needs looks (1 or more)")
        if self.method == "anytime" and (self.looks is not None or self.futility is not None):
            raise ValueError("sequential.method: anytime takes no looks or futility")
        if self.futility is not None and self.looks == 1:
            raise ValueError("sequential.futility: a single look has no early stop")
        return self


def _omitted(value: object) -> bool:
    return value is None


class ClaimBase(WireModel):
    """The fields every claim kind shares (DESIGN §4)."""

    name: Name = Field(description="the claim's name; re-posting a changed spec makes a version")
    experiment: Name = Field(description="the experiment whose units it is evaluated on")
    hypothesis: str = Field(default="", max_length=10_000, description="the claim in words")
    alpha: float = Field(
        default=0.05,
        ge=MIN_ALPHA,
        lt=0.5,
        allow_inf_nan=False,
        description="significance level, at least 0.0001 and below 0.5; intervals are "
        "1 - alpha (smaller levels need tail quantiles the bootstrap draws cannot resolve)",
    )
    n_boot: StrictInt = Field(default=10_000, ge=100, le=1_000_000, description="bootstrap draws")
    seed: StrictInt = Field(
        default=0, ge=0, le=2**63 - 1, description="seed of every random draw of the evaluation"
    )
    bootstrap: BootstrapSpec = Field(
        default=BootstrapSpec(), description="the resampling scheme over independent units"
    )
    where: dict[Name, WhereValue] = Field(
        default_factory=dict,
        max_length=MAX_WHERE_KEYS,
        description="keep only units whose key or covariate has this value (or one of this "
        f"list of at most {MAX_WHERE_VALUES}; at most {MAX_WHERE_KEYS} keys, text up to "
        f"{MAX_WHERE_STRING} characters)",
    )
    unit: tuple[Name, ...] | None = Field(
        default=None, description="the keys of one independent unit; default the experiment's"
    )
    unit_exception: str | None = Field(
        default=None, max_length=1_000, description="why a unit other than the default is used"
    )
    scheme_exception: str | None = Field(
        default=None,
        exclude_if=_omitted,  # unset: the spec's hash is as before the field existed
        max_length=1_000,
        description="why a stated bootstrap.scheme weaker than the one the units imply is used "
        "(iid on pairs, one-way on a crossed or shared design, crossed on a shared one)",
    )
    requires: tuple[Requirement, ...] = Field(
        default=(),
        description="guards: morphology_varies (the target's measure must differ), and "
        "{control: <claim>} (a positive control: the claim's fail reads inconclusive until "
        "that claim's latest verdict on current data is pass)",
    )
    requires_measure: Name | None = Field(
        default=None, description="the measure of the morphology_varies guard and scratch_only"
    )
    expect: Expect | None = Field(
        default=None,
        description="the verdict gate check expects (default: pass), or refused: the "
        "service must refuse the claim (422), as a guard should",
    )
    preregister: StrictBool = Field(
        default=False, description="register only, before any of the experiment's rows exist"
    )
    family: Name | None = Field(
        default=None, description="a family of claims whose p-values are adjusted together"
    )
    family_correction: Literal["holm", "bh"] | None = Field(
        default=None, description="holm (default) or bh"
    )
    plan: PlanSpec | None = Field(
        default=None,
        exclude_if=_omitted,
        description="the planned size: {units: N} or {per_key: {key: levels}}; evaluations "
        "before it is reached are interim (omitted: no plan; the spec's hash is as before)",
    )
    sequential: SequentialSpec | None = Field(
        default=None,
        exclude_if=_omitted,
        description="{looks: K, spending, futility?}, {looks: 1} or {method: anytime}; "
        "omitted (and no plan): each evaluation on new data is a look k tested at "
        "6 alpha / (pi^2 k^2) (docs/sequential.md)",
    )

    @model_validator(mode="after")
    def _sequential_fits(self) -> ClaimBase:
        kind = getattr(self, "kind", None)
        method = None if self.sequential is None else self.sequential.method
        if method == "anytime" and kind != "contrast":
            raise ValueError(
                f"sequential.method: anytime is for a contrast of outcomes in [0, 1], "
                f"not a {kind} claim"
            )
        if method == "anytime" and self.plan is not None:
            raise ValueError("plan: an anytime-valid claim needs no plan (it may stop at any look)")
        return self

    @model_validator(mode="after")
    def _controls_are_other_claims(self) -> ClaimBase:
        names = [r.control for r in self.requires if isinstance(r, ControlRequirement)]
        if self.name in names:
            raise ValueError(
                f"requires: claim {self.name!r} names itself as its positive control; a "
                "control is another claim, one that shows the assay can detect the effect"
            )
        if len(set(names)) != len(names):
            raise ValueError(f"requires: a control is named twice ({names})")
        return self


class BeatsBaselineClaim(ClaimBase):
    """Does a predictor of an outcome beat every applicable trivial baseline?"""

    kind: Literal["beats_baseline"] = Field(description="beats_baseline")
    outcome: Name = Field(description="the measure predicted")
    predictor: CovariatePredictor | ModelPredictor = Field(description="the claim's predictor")
    baselines: tuple[Baseline, ...] = Field(
        default=("target_prior", "scratch_only", "class_bit"),
        description="the baselines that compete (all are computed and reported)",
    )
    metric: Metric = Field(default="spearman", description="spearman or pearson")
    margin: float = Field(
        default=0.0,
        ge=-MAX_MARGIN,
        le=MAX_MARGIN,
        allow_inf_nan=False,
        description="the difference of metrics the interval must exceed, in [-2, 2] (both "
        "metrics are correlations, so their difference lies there)",
    )
    baseline_cv: Literal["leave_one_unit_out"] | LeaveOneGroupOut | None = Field(
        default=None,
        description="the baselines' cross-validation: leave_one_unit_out or "
        "{leave_one_group_out: <key>}; null: the claim's own (leave_one_unit_out for a covariate)",
    )


class AssociationClaim(ClaimBase):
    """Is there an association between x and the outcome (a pairwise law)?"""

    kind: Literal["association"] = Field(description="association")
    outcome: Name = Field(description="the measure")
    x: XSpec = Field(description="what the outcome is correlated with")
    metric: Metric = Field(default="spearman", description="spearman or pearson")
    direction: Literal["positive", "negative", "nonzero"] = Field(
        default="nonzero", description="the side of 0 the interval must lie on"
    )
    residualize: tuple[Name, Name] | None = Field(
        default=None,
        description="[key1, key2]: correlate x with the outcome minus its additive main "
        "effects of these two keys (a two-way least-squares fit on the claim's units, fitted "
        "once and held fixed under the bootstrap), e.g. [target, source] for the "
        "pair-interaction residual",
    )


class BestOfCandidate(ModelPredictor):
    """One candidate of a best_of claim: a model on a feature set, with an optional label."""

    label: Name | None = Field(
        default=None, description="the candidate's name in the verdict (default model:features)"
    )


#: The most candidates a best_of claim may compare (each is fitted under its cv).
MAX_CANDIDATES = 64


class BestOfClaim(ClaimBase):
    """Does the best of several model predictors, its selection accounted for, predict?"""

    kind: Literal["best_of"] = Field(description="best_of")
    outcome: Name = Field(description="the measure predicted")
    candidates: tuple[BestOfCandidate, ...] = Field(
        min_length=2,
        max_length=MAX_CANDIDATES,
        description="the model predictors compared (model x feature set, each with its cv); "
        "the one with the best held-out metric is selected",
    )
    metric: Metric = Field(default="spearman", description="spearman or pearson")
    direction: Literal["positive", "negative"] = Field(
        default="positive",
        description="which correlation is best (the largest, or the most negative) and the "
        "side of 0 the selected candidate's interval must lie on",
    )


class ContrastClaim(ClaimBase):
    """Does condition A beat condition B, paired by unit?"""

    kind: Literal["contrast"] = Field(description="contrast")
    outcome: Name | None = Field(default=None, description="the measure (a contrast by levels)")
    factor: Name | None = Field(default=None, description="the key or covariate of the levels")
    levels: tuple[WhereScalar, WhereScalar] | None = Field(
        default=None,
        description="[A, B]: the difference is A - B (compared as text); each a number "
        "(finite), a boolean or a text of at most 256 characters",
    )
    paired_by: tuple[Name, ...] = Field(
        default=(), description="the keys pairing A with B (default: the unit's other keys)"
    )
    measures: tuple[Name, Name] | None = Field(
        default=None, description="[a, b]: the difference a - b within each unit"
    )
    direction: Literal["greater", "less", "nonzero"] = Field(
        default="nonzero", description="the side of 0 the interval must lie on"
    )
    estimand: Literal["mean", "median"] = Field(
        exclude_if=lambda value: value == "mean",  # the default: the hash is as before
        default="mean",
        description="what the contrast estimates: mean (the mean paired difference; below "
        "60 iid pairs a skewness beyond the calibrated limit makes it inconclusive) or "
        "median (the exact sign test and its order-statistic interval: no symmetry assumed; "
        "independent pairs only)",
    )
    volume_control: VolumeControl | None = Field(
        default=None, description="required over a diversity factor: the budget held equal"
    )
    diversity: StrictBool | None = Field(
        default=None, description="whether the factor is a diversity factor (default: by name)"
    )

    @model_validator(mode="after")
    def _one_form(self) -> ContrastClaim:
        by_levels = self.factor is not None or self.levels is not None
        if by_levels and self.measures is not None:
            raise ValueError("measures: give either factor/levels or measures, not both")
        if self.measures is None:
            if self.factor is None or self.levels is None or self.outcome is None:
                raise ValueError(
                    "factor: a contrast by levels needs outcome, factor and levels "
                    "(or give measures: [a, b])"
                )
        return self


class FlatnessClaim(ClaimBase):
    """Is a curve over an ordered factor a law rather than a ceiling?"""

    kind: Literal["flatness"] = Field(description="flatness")
    outcome: Name = Field(description="the measure")
    x: Name = Field(description="the ordered factor (a number)")
    curve_by: Name = Field(description="the key whose levels are the curves")
    flat_range: float = Field(
        default=0.06,
        ge=MIN_FLAT_RANGE,
        le=MAX_FLAT_RANGE,
        allow_inf_nan=False,
        description="a curve whose range is below this is flat; in [1e-9, 1e9] (below, "
        "only float rounding separates a flat curve from another)",
    )
    allowance: float = Field(
        default=1 / 3,
        ge=0.0,
        le=1.0,
        allow_inf_nan=False,
        description="the largest fraction of flat curves allowed",
    )


class OverdispersionClaim(ClaimBase):
    """Do units within a group differ beyond binomial evaluation noise?"""

    kind: Literal["overdispersion"] = Field(description="overdispersion")
    outcome: Name = Field(description="a proportion with trials")
    group_by: Name = Field(description="the key whose levels are the groups")


class VarianceComponentsClaim(ClaimBase):
    """Descriptive: the shares of the outcome's variance (never passes or fails)."""

    kind: Literal["variance_components"] = Field(description="variance_components")
    outcome: Name = Field(description="the measure")
    factors: tuple[Name, Name] = Field(description="the two factors, the first entered first")


ClaimSpec = Annotated[
    BeatsBaselineClaim
    | AssociationClaim
    | BestOfClaim
    | ContrastClaim
    | FlatnessClaim
    | OverdispersionClaim
    | VarianceComponentsClaim,
    Field(discriminator="kind"),
]


class ClaimEnvelope(WireModel):
    """Wrapper used to validate one ClaimSpec from any JSON object."""

    claim: ClaimSpec = Field(
        description="one claim spec; its `kind` selects the model (beats_baseline, "
        "association, best_of, contrast, flatness, overdispersion, variance_components)"
    )


class Registration(WireModel):
    """``POST /claims`` with ``preregister: true`` (201): the claim is stored, not evaluated."""

    claim: str = Field(description="the claim's name")
    claim_version: int = Field(description="the version stored (or found unchanged)")
    preregistered: bool = Field(description="registered before any of its data existed")
    status: Literal["registered", "unchanged"] = Field(
        default="registered",
        description="registered: a new version; unchanged: the same spec was already stored",
    )


class ClaimInfo(WireModel):
    """A registered claim: its latest version and spec."""

    name: str = Field(description="the claim's name")
    version: int = Field(description="the latest version, from 1")
    kind: str = Field(description="the claim's kind")
    experiment: str = Field(description="the experiment it is about")
    spec: ClaimSpec = Field(description="the spec of that version, as stored")
    spec_hash: str = Field(description="sha256 of the spec (without preregister)")
    preregistered: bool = Field(description="registered before any of its data existed")
    created_at: str = Field(description="when this version was stored (ISO 8601, UTC)")
