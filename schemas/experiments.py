"""Experiment registration (DESIGN §4)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import ConfigDict, Field, model_validator

from ._base import Name, WireModel

MeasureType = Literal["proportion", "count", "real"]
CovariateType = Literal["real", "bool", "category"]


class MeasureSpec(WireModel):
    """One measured outcome. A proportion may name the count measure holding its trials."""

    type: MeasureType = Field(
        description="proportion (in [0, 1]), count (a non-negative integer) or real (finite)"
    )
    trials: Name | None = Field(
        default=None,
        description="for a proportion: the count measure holding its number of trials, so "
        "replicates pool as successes / trials",
    )


class ExperimentRoles(WireModel):
    """What the standard baselines and guards read, named by the experiment (never guessed).

    Every field is optional: a baseline whose role is not declared is skipped with a
    warning that names the missing role.
    """

    model_config = ConfigDict(
        serialize_by_alias=True,
        validate_by_name=True,
        json_schema_extra={
            "examples": [
                {"source": "source", "target": "target", "scratch": "success_scratch",
                 "class": "class"}
            ]
        },
    )

    target: Name | None = Field(
        default=None,
        description="the unit key naming the target body (read by target_prior, class_bit, "
        "within_class and the morphology_varies guard)",
    )
    source: Name | None = Field(
        default=None,
        description="the unit key naming the source body (read by pair_difference and "
        "source features)",
    )
    heldout: Name | None = Field(
        default=None,
        description="the unit key naming the held-out body of a leave-one-out design; it "
        "plays the target where no target is declared",
    )
    scratch: Name | None = Field(
        default=None,
        description="the measure holding the target's from-scratch success (scratch_only, "
        "and morphology_varies unless the claim names requires_measure)",
    )
    class_: Name | None = Field(
        default=None,
        alias="class",
        description="the target's class (class_bit, within_class): a covariate, or else an "
        "attribute of the target's entity",
    )

    def target_key(self) -> str | None:
        """The key playing the target: ``target``, else ``heldout``."""
        return self.target if self.target is not None else self.heldout


class ExperimentSpec(WireModel):
    """An experiment: what identifies one independent unit, and what is measured on it."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "name": "embodiment.pairwise.v1",
                    "description": "frozen-core BC transfer over ordered cross-morphology pairs",
                    "unit_keys": ["source", "target"],
                    "replicate_key": "seed",
                    "measures": {
                        "success_transfer": {"type": "proportion", "trials": "n_eval"},
                        "success_scratch": {"type": "proportion", "trials": "n_eval"},
                        "transfer_gain": {"type": "real"},
                        "n_eval": {"type": "count"},
                    },
                    "covariates": {"distance": "real", "class_match": "bool"},
                    "entities": {"source": "morphology", "target": "morphology"},
                    "roles": {
                        "source": "source",
                        "target": "target",
                        "scratch": "success_scratch",
                        "class": "class",
                    },
                }
            ]
        }
    )

    name: Name = Field(
        description="the experiment's name; a changed spec needs a new one (e.g. a .v2 suffix)"
    )
    description: str = Field(default="", max_length=10_000, description="what it measures")
    unit_keys: tuple[Name, ...] = Field(
        min_length=1,
        max_length=8,
        description="the ordered key names that identify one independent unit, e.g. "
        "[source, target]",
    )
    replicate_key: Name | None = Field(
        default=None,
        description="the name of the pseudo-replicate key (e.g. seed); rows of one unit that "
        "differ only in it are averaged (pooled) into that unit",
    )
    measures: dict[Name, MeasureSpec] = Field(
        min_length=1, description="measure name -> its type (and trials, for a proportion)"
    )
    covariates: dict[Name, CovariateType] = Field(
        default_factory=dict,
        description="covariate name -> real | bool | category: unit-level facts, identical "
        "across the replicates of a unit",
    )
    entities: dict[Name, Name] = Field(
        default_factory=dict,
        description="unit key -> entity kind (e.g. source -> morphology), so claims can read "
        "the named entities' attributes",
    )

    roles: ExperimentRoles | None = Field(
        default=None,
        description="which key is the target, the source, the held-out body, which measure "
        "is the from-scratch success and which covariate or entity attribute the class; "
        "baselines and guards read only these (a spec without roles reads none)",
    )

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
        if self.roles is not None:
            self._check_roles(self.roles)
        return self

    def _check_roles(self, roles: ExperimentRoles) -> None:
        for role in ("target", "source", "heldout"):
            key = getattr(roles, role)
            if key is not None and key not in self.unit_keys:
                raise ValueError(
                    f"roles.{role}: {key!r} is not a unit key (expected one of "
                    f"{list(self.unit_keys)})"
                )
        if roles.scratch is not None and roles.scratch not in self.measures:
            raise ValueError(
                f"roles.scratch: {roles.scratch!r} is not a measure (expected one of "
                f"{list(self.measures)})"
            )
        target = roles.target_key()
        if (
            roles.class_ is not None
            and roles.class_ not in self.covariates
            and (target is None or target not in self.entities)
        ):
            raise ValueError(
                f"roles.class: {roles.class_!r} is not a covariate, and no target key with an "
                "entity kind is declared to read it as an entity attribute from"
            )

    def trials_measures(self) -> frozenset[str]:
        """Count measures that serve as the trials of some proportion."""
        return frozenset(m.trials for m in self.measures.values() if m.trials is not None)


PROTOCOL_HASH_PATTERN = r"^sha256:[0-9a-f]{64}$"


class ExperimentProtocol(WireModel):
    """The protocol that makes an experiment's rows: who produces them and with what.

    Two runs whose ``hash`` is equal make interchangeable rows (the plan's name is only a
    label: a plan file equal to a registered plan is the same protocol). The service
    records the first protocol of an experiment and refuses any other, so the rows of two
    protocols (a null and a planted plan, a smoke and a full budget) never mix.
    """

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "producer": "embodiment",
                    "plan": "smoke",
                    "hash": "sha256:" + "0" * 64,
                    "determinants": {"task": "reach.v1", "budget": {"n_eval": 10}},
                }
            ]
        }
    )

    producer: Name = Field(description="the producer that makes the rows")
    plan: str = Field(
        min_length=1,
        max_length=1_000,
        description="the plan (a name or a file path) of the run that recorded it; a label",
    )
    hash: str = Field(
        pattern=PROTOCOL_HASH_PATTERN,
        description="sha256 of the producer and the determinants' canonical JSON: equal "
        "hashes make interchangeable rows",
    )
    determinants: dict[str, Any] = Field(
        default_factory=dict,
        description="what determines the rows besides each item's unit and seed (task "
        "version, budget, generative model), as JSON",
    )


class ProtocolRecord(WireModel):
    """The answer to recording a protocol."""

    experiment: Name = Field(description="the experiment")
    protocol: ExperimentProtocol = Field(description="the protocol the experiment records")
    recorded: bool = Field(
        description="true when this request recorded it; false when it was already recorded"
    )


class ExperimentInfo(WireModel):
    """An experiment as the service returns it."""

    spec: ExperimentSpec = Field(description="the spec as registered")
    spec_hash: str = Field(description="sha256 of the spec's canonical JSON (object keys sorted)")
    created_at: str = Field(description="when it was registered (ISO 8601, UTC)")
    n_rows: int = Field(description="stored rows (one per unit and replicate)")
    n_units: int = Field(description="distinct independent units among them")
    protocol: ExperimentProtocol | None = Field(
        default=None,
        description="the protocol that made its rows, recorded by the first producer run; "
        "null while none is recorded (no run yet, or rows imported)",
    )
