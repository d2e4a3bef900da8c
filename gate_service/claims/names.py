"""Resolving a claim's names against its experiment: unit, target and source keys."""

from __future__ import annotations

from schemas import ExperimentSpec
from schemas.claims import ClaimBase, ContrastClaim

#: Factor names treated as a diversity factor when a contrast does not say (`diversity: null`).
DIVERSITY_FACTORS = frozenset({"k", "n_sources", "num_sources", "diversity"})
#: The target's from-scratch success: the default measure of `morphology_varies` and `scratch_only`.
SCRATCH_MEASURE = "success_scratch"


def effective_unit(spec: ClaimBase, experiment: ExperimentSpec) -> tuple[str, ...]:
    """The claim's unit: `spec.unit`, or the experiment's unit keys."""
    return tuple(spec.unit) if spec.unit is not None else tuple(experiment.unit_keys)


def is_default_unit(unit: tuple[str, ...], experiment: ExperimentSpec) -> bool:
    """The same set of keys as the experiment's unit (order does not matter)."""
    return set(unit) == set(experiment.unit_keys) and len(unit) == len(experiment.unit_keys)


def uses_replicates(spec: ClaimBase, experiment: ExperimentSpec) -> bool:
    """The unit includes the replicate key: seeds counted as units."""
    key = experiment.replicate_key
    return key is not None and key in effective_unit(spec, experiment)


def target_key(experiment: ExperimentSpec) -> str | None:
    """The unit key naming the target body: ``target``, ``heldout``, or the only entity key."""
    for name in ("target", "heldout"):
        if name in experiment.unit_keys:
            return name
    mapped = [k for k in experiment.unit_keys if k in experiment.entities]
    return mapped[0] if len(mapped) == 1 else None


def source_key(experiment: ExperimentSpec) -> str | None:
    """The unit key naming the source body: ``source``, or the other of two entity keys."""
    if "source" in experiment.unit_keys:
        return "source"
    target = target_key(experiment)
    others = [k for k in experiment.unit_keys if k in experiment.entities and k != target]
    return others[0] if len(others) == 1 and target is not None else None


def scratch_measure(spec: ClaimBase) -> str:
    return spec.requires_measure or SCRATCH_MEASURE


def is_diversity_contrast(spec: ContrastClaim) -> bool:
    if spec.diversity is not None:
        return spec.diversity
    return spec.factor is not None and spec.factor in DIVERSITY_FACTORS
