"""Resolving a claim's names against its experiment: its unit, and the declared roles
(target, source, scratch measure, class; `roles.roles_of`), never guessed from names."""

from __future__ import annotations

from schemas import ExperimentSpec
from schemas.claims import ClaimBase, ContrastClaim

from .roles import roles_of

#: Factor names treated as a diversity factor when a contrast does not say (`diversity: null`).
DIVERSITY_FACTORS = frozenset({"k", "n_sources", "num_sources", "diversity"})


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
    """The unit key the experiment declares as its target (``roles.target``, else
    ``roles.heldout``); None when it declares neither."""
    return roles_of(experiment).target_key()


def source_key(experiment: ExperimentSpec) -> str | None:
    """The unit key the experiment declares as its source (``roles.source``)."""
    return roles_of(experiment).source


def scratch_measure(spec: ClaimBase, experiment: ExperimentSpec) -> str | None:
    """The claim's ``requires_measure``, else the experiment's ``roles.scratch``."""
    return spec.requires_measure or roles_of(experiment).scratch


def class_role(experiment: ExperimentSpec) -> str | None:
    """The declared class: a covariate's name, or an attribute of the target's entity."""
    return roles_of(experiment).class_


def is_diversity_contrast(spec: ContrastClaim) -> bool:
    if spec.diversity is not None:
        return spec.diversity
    return spec.factor is not None and spec.factor in DIVERSITY_FACTORS
