"""Registration-time checks of a claim against its experiment (before any data exist).

Every failure raises `ClaimRefused` whose message starts with the field path.
"""

from __future__ import annotations

from collections.abc import Iterable

from schemas import ExperimentSpec
from schemas.claims import (
    AssociationClaim,
    BeatsBaselineClaim,
    ClaimBase,
    ContrastClaim,
    CovariatePredictor,
    FlatnessClaim,
    LeaveOneGroupOut,
    ModelPredictor,
    OverdispersionClaim,
    VarianceComponentsClaim,
)

from .base import ClaimRefused
from .frame import normalise
from .names import (
    effective_unit,
    is_default_unit,
    is_diversity_contrast,
    scratch_measure,
    source_key,
    target_key,
    uses_replicates,
)


def _known(experiment: ExperimentSpec) -> str:
    return (
        f"unit keys {list(experiment.unit_keys)}, measures {sorted(experiment.measures)}, "
        f"covariates {sorted(experiment.covariates)}"
    )


def _measure(field: str, name: str, experiment: ExperimentSpec) -> None:
    if name not in experiment.measures:
        raise ClaimRefused(
            f"{field}: {name!r} is not a measure of {experiment.name!r} "
            f"(measures: {sorted(experiment.measures)})"
        )


def _label(field: str, name: str, spec: ClaimBase, experiment: ExperimentSpec) -> None:
    """A unit key, a covariate, or (when the unit includes it) the replicate key."""
    if name in experiment.unit_keys or name in experiment.covariates:
        return
    if name == experiment.replicate_key and uses_replicates(spec, experiment):
        return
    raise ClaimRefused(
        f"{field}: {name!r} is not a unit key or covariate of {experiment.name!r} "
        f"({_known(experiment)})"
    )


def _numeric_covariate(field: str, name: str, experiment: ExperimentSpec) -> None:
    kind = experiment.covariates.get(name)
    if kind is None:
        raise ClaimRefused(
            f"{field}: {name!r} is not a covariate of {experiment.name!r} "
            f"(covariates: {sorted(experiment.covariates)})"
        )
    if kind == "category":
        raise ClaimRefused(f"{field}: covariate {name!r} is a category, not a number")


def _in_unit(field: str, names: Iterable[str], unit: tuple[str, ...], exp: ExperimentSpec) -> None:
    """Keys that must be constant within the claim's units."""
    for name in names:
        if name in exp.unit_keys and name not in unit:
            raise ClaimRefused(
                f"{field}: key {name!r} varies within the claim's unit {list(unit)}; "
                "use keys of the unit"
            )


def _common(spec: ClaimBase, experiment: ExperimentSpec) -> tuple[str, ...]:
    if spec.experiment != experiment.name:
        raise ClaimRefused(
            f"experiment: the claim names {spec.experiment!r}, not {experiment.name!r}"
        )
    unit = effective_unit(spec, experiment)
    allowed = set(experiment.unit_keys)
    if experiment.replicate_key is not None:
        allowed.add(experiment.replicate_key)
    if not unit:
        raise ClaimRefused("unit: must name at least one key")
    if len(set(unit)) != len(unit):
        raise ClaimRefused(f"unit: keys must be distinct, got {list(unit)}")
    unknown = [k for k in unit if k not in allowed]
    if unknown:
        raise ClaimRefused(
            f"unit: {unknown} are not unit keys (or the replicate key) of {experiment.name!r} "
            f"(unit keys {list(experiment.unit_keys)}, replicate key {experiment.replicate_key!r})"
        )
    if not is_default_unit(unit, experiment) and not (spec.unit_exception or "").strip():
        raise ClaimRefused(
            f"unit_exception: the unit {list(unit)} differs from the experiment's unit keys "
            f"{list(experiment.unit_keys)}; a different unit needs a stated unit_exception"
        )
    for name in spec.where:
        _label(f"where.{name}", name, spec, experiment)
    for name in spec.bootstrap.keys:
        if name in experiment.covariates and experiment.covariates[name] == "real":
            raise ClaimRefused(f"bootstrap.keys: covariate {name!r} is real, not a level")
        _label("bootstrap.keys", name, spec, experiment)
    _in_unit("bootstrap.keys", spec.bootstrap.keys, unit, experiment)
    if spec.requires_measure is not None:
        _measure("requires_measure", spec.requires_measure, experiment)
    if "morphology_varies" in spec.requires:
        if target_key(experiment) is None:
            raise ClaimRefused(
                "requires: morphology_varies needs a target key (a unit key 'target' or "
                f"'heldout', or exactly one entity-mapped key); {experiment.name!r} has none"
            )
        _measure("requires_measure", scratch_measure(spec), experiment)
    return unit


def _beats_baseline(
    spec: BeatsBaselineClaim, experiment: ExperimentSpec, unit: tuple[str, ...]
) -> None:
    _measure("outcome", spec.outcome, experiment)
    predictor = spec.predictor
    if isinstance(predictor, CovariatePredictor):
        _numeric_covariate("predictor.covariate", predictor.covariate, experiment)
        return
    assert isinstance(predictor, ModelPredictor)
    features = predictor.features
    needs: list[tuple[str, str | None]] = []
    if features in ("pair_difference", "target"):
        needs.append(("target", target_key(experiment)))
    if features in ("pair_difference", "source"):
        needs.append(("source", source_key(experiment)))
    for role, key in needs:
        if key is None or key not in experiment.entities:
            raise ClaimRefused(
                f"predictor.features: {features!r} needs an entity-mapped {role} unit key; "
                f"{experiment.name!r} maps {sorted(experiment.entities)}"
            )
        _in_unit("predictor.features", [key], unit, experiment)
    if isinstance(features, tuple):
        if not features:
            raise ClaimRefused("predictor.features: the list of features is empty")
        for name in features:
            if "." in name:
                key = name.split(".", 1)[0]
                if key not in experiment.entities:
                    raise ClaimRefused(
                        f"predictor.features: {name!r}: {key!r} is not an entity-mapped unit key "
                        f"(entity keys: {sorted(experiment.entities)})"
                    )
                _in_unit("predictor.features", [key], unit, experiment)
            elif name not in experiment.covariates:
                raise ClaimRefused(
                    f"predictor.features: {name!r} is neither a covariate nor 'key.feature' "
                    f"(covariates: {sorted(experiment.covariates)})"
                )
    if isinstance(predictor.cv, LeaveOneGroupOut):
        group = predictor.cv.leave_one_group_out
        _label("predictor.cv.leave_one_group_out", group, spec, experiment)
        _in_unit("predictor.cv.leave_one_group_out", [group], unit, experiment)


def _association(spec: AssociationClaim, experiment: ExperimentSpec) -> None:
    _measure("outcome", spec.outcome, experiment)
    if spec.x.covariate is not None:
        _numeric_covariate("x.covariate", spec.x.covariate, experiment)
    if spec.x.measure is not None:
        _measure("x.measure", spec.x.measure, experiment)
        if spec.x.measure == spec.outcome:
            raise ClaimRefused("x.measure: x and outcome are the same measure")


def _contrast(spec: ContrastClaim, experiment: ExperimentSpec, unit: tuple[str, ...]) -> None:
    if spec.outcome is not None:
        _measure("outcome", spec.outcome, experiment)
    if spec.measures is not None:
        a, b = spec.measures
        _measure("measures", a, experiment)
        _measure("measures", b, experiment)
        if a == b:
            raise ClaimRefused(f"measures: the two measures must differ, got [{a!r}, {b!r}]")
    else:
        factor = spec.factor
        assert factor is not None and spec.levels is not None
        _label("factor", factor, spec, experiment)
        _in_unit("factor", [factor], unit, experiment)
        if normalise(spec.levels[0]) == normalise(spec.levels[1]):
            raise ClaimRefused(f"levels: the two levels must differ, got {list(spec.levels)}")
        for name in spec.paired_by:
            if name == factor:
                raise ClaimRefused(f"paired_by: {name!r} is the factor itself")
            _label("paired_by", name, spec, experiment)
        _in_unit("paired_by", spec.paired_by, unit, experiment)
        if not spec.paired_by and factor not in unit:
            raise ClaimRefused(
                f"paired_by: a contrast over covariate {factor!r} needs paired_by keys"
            )
        pairing = spec.paired_by or tuple(k for k in unit if k != factor)
        if not pairing:
            raise ClaimRefused(
                f"paired_by: the unit {list(unit)} has no key besides the factor to pair by"
            )
        for name in spec.bootstrap.keys:
            if name in experiment.unit_keys and name not in pairing:
                raise ClaimRefused(
                    f"bootstrap.keys: {name!r} is not one of the pairing keys {list(pairing)}; "
                    "the contrast resamples pairs"
                )
    if is_diversity_contrast(spec):
        if spec.volume_control is None:
            raise ClaimRefused(
                f"volume_control: a contrast over the diversity factor {spec.factor!r} is "
                "volume-confounded unless it declares volume_control: {budget: <measure or "
                "covariate>} and the compared arms have equal budget"
            )
    if spec.volume_control is not None:
        budget = spec.volume_control.budget
        if budget not in experiment.measures and budget not in experiment.covariates:
            raise ClaimRefused(
                f"volume_control.budget: {budget!r} is not a measure or covariate of "
                f"{experiment.name!r}"
            )


def _flatness(spec: FlatnessClaim, experiment: ExperimentSpec, unit: tuple[str, ...]) -> None:
    _measure("outcome", spec.outcome, experiment)
    _label("x", spec.x, spec, experiment)
    _label("curve_by", spec.curve_by, spec, experiment)
    _in_unit("curve_by", [spec.curve_by], unit, experiment)
    _in_unit("x", [spec.x], unit, experiment)
    if spec.x == spec.curve_by:
        raise ClaimRefused("curve_by: must differ from x")
    if experiment.covariates.get(spec.x) == "category":
        raise ClaimRefused(f"x: covariate {spec.x!r} is a category, not an ordered number")
    if spec.bootstrap.scheme != "iid":
        raise ClaimRefused(
            "bootstrap.scheme: a flatness claim resamples whole curves iid; "
            f"scheme {spec.bootstrap.scheme!r} is not supported"
        )


def _overdispersion(
    spec: OverdispersionClaim, experiment: ExperimentSpec, unit: tuple[str, ...]
) -> None:
    _measure("outcome", spec.outcome, experiment)
    measure = experiment.measures[spec.outcome]
    if measure.type != "proportion" or measure.trials is None:
        raise ClaimRefused(
            f"outcome: overdispersion needs a proportion with trials; {spec.outcome!r} is a "
            f"{measure.type}" + ("" if measure.type != "proportion" else " without trials")
        )
    _label("group_by", spec.group_by, spec, experiment)
    _in_unit("group_by", [spec.group_by], unit, experiment)


def _variance_components(
    spec: VarianceComponentsClaim, experiment: ExperimentSpec, unit: tuple[str, ...]
) -> None:
    _measure("outcome", spec.outcome, experiment)
    a, b = spec.factors
    if a == b:
        raise ClaimRefused(f"factors: the two factors must differ, got [{a!r}, {b!r}]")
    for name in spec.factors:
        _label("factors", name, spec, experiment)
    _in_unit("factors", spec.factors, unit, experiment)


def validate_against_experiment(spec: ClaimBase, experiment: ExperimentSpec) -> None:
    """Refuse a claim whose names or design do not fit its experiment (raises ClaimRefused)."""
    unit = _common(spec, experiment)
    if isinstance(spec, BeatsBaselineClaim):
        _beats_baseline(spec, experiment, unit)
    elif isinstance(spec, AssociationClaim):
        _association(spec, experiment)
    elif isinstance(spec, ContrastClaim):
        _contrast(spec, experiment, unit)
    elif isinstance(spec, FlatnessClaim):
        _flatness(spec, experiment, unit)
    elif isinstance(spec, OverdispersionClaim):
        _overdispersion(spec, experiment, unit)
    elif isinstance(spec, VarianceComponentsClaim):
        _variance_components(spec, experiment, unit)
    else:  # pragma: no cover - the union is closed
        raise ClaimRefused(f"kind: unknown claim kind {type(spec).__name__}")
