"""Experiment registration (DESIGN §4)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from ._base import Name, WireModel

MeasureType = Literal["proportion", "count", "real"]
CovariateType = Literal["real", "bool", "category"]


class MeasureSpec(WireModel):
    """One measured outcome. A proportion may name the count measure holding its trials."""

    type: MeasureType
    trials: Name | None = None


class ExperimentSpec(WireModel):
    """An experiment: what identifies one independent unit, and what is measured on it."""

    name: Name
    description: str = Field(default="", max_length=10_000)
    unit_keys: tuple[Name, ...] = Field(min_length=1, max_length=8)
    replicate_key: Name | None = None
    measures: dict[Name, MeasureSpec] = Field(min_length=1)
    covariates: dict[Name, CovariateType] = Field(default_factory=dict)
    entities: dict[Name, Name] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _consistent(self) -> ExperimentSpec:
        if len(set(self.unit_keys)) != len(self.unit_keys):
            raise ValueError("unit_keys: keys must be distinct")
        if self.replicate_key is not None and self.replicate_key in self.unit_keys:
            raise ValueError(
                f"replicate_key: {self.replicate_key!r} is also a unit key; "
                "a replicate cannot identify a unit"
            )
        names = [*self.unit_keys, *self.measures, *self.covariates]
        if self.replicate_key is not None:
            names.append(self.replicate_key)
        clashes = sorted({n for n in names if names.count(n) > 1})
        if clashes:
            raise ValueError(
                f"measures/covariates: names used twice across unit keys, measures and "
                f"covariates: {clashes}"
            )
        for measure, spec in self.measures.items():
            if spec.trials is None:
                continue
            if spec.type != "proportion":
                raise ValueError(f"measures.{measure}.trials: only a proportion has trials")
            target = self.measures.get(spec.trials)
            if target is None or target.type != "count":
                raise ValueError(
                    f"measures.{measure}.trials: {spec.trials!r} must name a count measure"
                )
        unknown = sorted(set(self.entities) - set(self.unit_keys))
        if unknown:
            raise ValueError(f"entities: {unknown} are not unit keys")
        return self

    def trials_measures(self) -> frozenset[str]:
        """Count measures that serve as the trials of some proportion."""
        return frozenset(m.trials for m in self.measures.values() if m.trials is not None)


class ExperimentInfo(WireModel):
    """An experiment as the service returns it."""

    spec: ExperimentSpec
    spec_hash: str
    created_at: str
    n_rows: int
    n_units: int
