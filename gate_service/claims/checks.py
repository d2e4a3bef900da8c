"""The registration-time checks every claim kind shares (before any data exist).

`common` checks the fields of `ClaimBase` and returns the claim's unit; each
kind's module checks its own fields with `measure`, `label`,
`numeric_covariate` and `in_unit` in its `validate(spec, experiment, unit)`.
Every failure raises `ClaimRefused` whose message starts with the field path.
"""

from __future__ import annotations

from collections.abc import Iterable

from schemas import ExperimentSpec
from schemas.claims import ClaimBase

from .base import ClaimRefused
from .names import effective_unit, is_default_unit, scratch_measure, target_key, uses_replicates
from .roles import declared_by


def known(experiment: ExperimentSpec) -> str:
    return (
        f"unit keys {list(experiment.unit_keys)}, measures {sorted(experiment.measures)}, "
        f"covariates {sorted(experiment.covariates)}"
    )


def measure(field: str, name: str, experiment: ExperimentSpec) -> None:
    """`name` must be a measure of the experiment."""
    if name not in experiment.measures:
        raise ClaimRefused(
            f"{field}: {name!r} is not a measure of {experiment.name!r} "
            f"(measures: {sorted(experiment.measures)})"
        )


def label(field: str, name: str, spec: ClaimBase, experiment: ExperimentSpec) -> None:
    """A unit key, a covariate, or (when the unit includes it) the replicate key."""
    if name in experiment.unit_keys or name in experiment.covariates:
        return
    if name == experiment.replicate_key and uses_replicates(spec, experiment):
        return
    raise ClaimRefused(
        f"{field}: {name!r} is not a unit key or covariate of {experiment.name!r} "
        f"({known(experiment)})"
    )


def numeric_covariate(field: str, name: str, experiment: ExperimentSpec) -> None:
    """`name` must be a real or bool covariate (a number)."""
    kind = experiment.covariates.get(name)
    if kind is None:
        raise ClaimRefused(
            f"{field}: {name!r} is not a covariate of {experiment.name!r} "
            f"(covariates: {sorted(experiment.covariates)})"
        )
    if kind == "category":
        raise ClaimRefused(f"{field}: covariate {name!r} is a category, not a number")


def in_unit(field: str, names: Iterable[str], unit: tuple[str, ...], exp: ExperimentSpec) -> None:
    """Unit keys among `names` must be keys of the claim's unit (constant within a unit)."""
    for name in names:
        if name in exp.unit_keys and name not in unit:
            raise ClaimRefused(
                f"{field}: key {name!r} varies within the claim's unit {list(unit)}; "
                "use keys of the unit"
            )


def common(spec: ClaimBase, experiment: ExperimentSpec) -> tuple[str, ...]:
    """Check the fields every kind has; returns the claim's effective unit."""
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
        label(f"where.{name}", name, spec, experiment)
    for name in spec.bootstrap.keys:
        if name in experiment.covariates and experiment.covariates[name] == "real":
            raise ClaimRefused(f"bootstrap.keys: covariate {name!r} is real, not a level")
        label("bootstrap.keys", name, spec, experiment)
    in_unit("bootstrap.keys", spec.bootstrap.keys, unit, experiment)
    if spec.requires_measure is not None:
        measure("requires_measure", spec.requires_measure, experiment)
    if "morphology_varies" in spec.requires:
        if target_key(experiment) is None:
            raise ClaimRefused(
                "requires: morphology_varies needs the experiment's roles.target (or "
                f"roles.heldout): {declared_by(experiment, 'target')}"
            )
        scratch = scratch_measure(spec, experiment)
        if scratch is None:
            raise ClaimRefused(
                "requires: morphology_varies needs a measure: name requires_measure, or "
                f"declare the experiment's roles.scratch ({declared_by(experiment, 'scratch')})"
            )
        measure("requires_measure", scratch, experiment)
    return unit
