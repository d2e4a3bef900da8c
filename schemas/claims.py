"""Claim specifications (a discriminated union on ``kind``) and the registry's answers.

See DESIGN §4 and §6; verdicts are in `schemas.verdicts`.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from ._base import Name, WireModel

Scheme = Literal["iid", "cluster", "crossed", "stratified"]
Metric = Literal["spearman", "pearson"]
Baseline = Literal["target_prior", "scratch_only", "class_bit", "within_class"]
Expect = Literal["pass", "fail", "inconclusive", "descriptive"]
FeatureSet = Literal["pair_difference", "target", "source"]
ModelName = Literal["ridge", "knn", "random_forest", "gradient_boosting"]


class BootstrapSpec(WireModel):
    scheme: Scheme = "iid"
    keys: tuple[Name, ...] = ()
    interval: Literal["percentile", "bca"] = "percentile"

    @model_validator(mode="after")
    def _keys_match_scheme(self) -> BootstrapSpec:
        need = {"iid": 0, "cluster": 1, "crossed": 2, "stratified": 1}[self.scheme]
        if len(self.keys) != need:
            raise ValueError(
                f"bootstrap.keys: scheme {self.scheme!r} needs exactly {need} key(s), "
                f"got {list(self.keys)}"
            )
        return self


class LeaveOneGroupOut(WireModel):
    leave_one_group_out: Name


class CovariatePredictor(WireModel):
    covariate: Name
    sign: Literal[-1, 1] = 1


class ModelPredictor(WireModel):
    model: ModelName
    features: FeatureSet | tuple[Name, ...] = "pair_difference"
    cv: Literal["leave_one_unit_out"] | LeaveOneGroupOut = "leave_one_unit_out"


class XSpec(WireModel):
    """The x of an association: a covariate or a measure of the same unit."""

    covariate: Name | None = None
    measure: Name | None = None

    @model_validator(mode="after")
    def _exactly_one(self) -> XSpec:
        if (self.covariate is None) == (self.measure is None):
            raise ValueError("x: give exactly one of covariate or measure")
        return self


class VolumeControl(WireModel):
    budget: Name


class ClaimBase(WireModel):
    name: Name
    experiment: Name
    hypothesis: str = Field(default="", max_length=10_000)
    alpha: float = Field(default=0.05, gt=0.0, lt=0.5)
    n_boot: int = Field(default=10_000, ge=100, le=1_000_000)
    seed: int = Field(default=0, ge=0)
    bootstrap: BootstrapSpec = BootstrapSpec()
    where: dict[Name, Any] = Field(default_factory=dict)
    unit: tuple[Name, ...] | None = None
    unit_exception: str | None = Field(default=None, max_length=1_000)
    requires: tuple[Literal["morphology_varies"], ...] = ()
    requires_measure: Name | None = None
    expect: Expect | None = None
    preregister: bool = False
    family: Name | None = None
    family_correction: Literal["holm", "bh"] | None = None


class BeatsBaselineClaim(ClaimBase):
    kind: Literal["beats_baseline"]
    outcome: Name
    predictor: CovariatePredictor | ModelPredictor
    baselines: tuple[Baseline, ...] = ("target_prior", "scratch_only", "class_bit")
    metric: Metric = "spearman"
    margin: float = 0.0


class AssociationClaim(ClaimBase):
    kind: Literal["association"]
    outcome: Name
    x: XSpec
    metric: Metric = "spearman"
    direction: Literal["positive", "negative", "nonzero"] = "nonzero"


class ContrastClaim(ClaimBase):
    kind: Literal["contrast"]
    outcome: Name | None = None
    factor: Name | None = None
    levels: tuple[Any, Any] | None = None
    paired_by: tuple[Name, ...] = ()
    measures: tuple[Name, Name] | None = None
    direction: Literal["greater", "less", "nonzero"] = "nonzero"
    volume_control: VolumeControl | None = None
    diversity: bool | None = None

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
    kind: Literal["flatness"]
    outcome: Name
    x: Name
    curve_by: Name
    flat_range: float = Field(default=0.06, gt=0.0)
    allowance: float = Field(default=1 / 3, ge=0.0, le=1.0)


class OverdispersionClaim(ClaimBase):
    kind: Literal["overdispersion"]
    outcome: Name
    group_by: Name


class VarianceComponentsClaim(ClaimBase):
    kind: Literal["variance_components"]
    outcome: Name
    factors: tuple[Name, Name]


ClaimSpec = Annotated[
    BeatsBaselineClaim
    | AssociationClaim
    | ContrastClaim
    | FlatnessClaim
    | OverdispersionClaim
    | VarianceComponentsClaim,
    Field(discriminator="kind"),
]


class ClaimEnvelope(WireModel):
    """Wrapper used to validate one ClaimSpec from any JSON object."""

    claim: ClaimSpec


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
