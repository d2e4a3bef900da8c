"""The roles an experiment declares (target, source, held-out body, scratch measure, class).

Baselines and guards read only declared roles; nothing is inferred from a key's name.
A spec registered before roles existed has none: `LEGACY_ROLES` gives the paper's and
the synthetic producer's experiments, by name, the roles they were evaluated with (the
mapping is explicit, so an experiment of yours named ``target`` gets no role from its
name). Any other spec without ``roles`` reads none, and each baseline that needs one is
skipped with a warning naming it.
"""

from __future__ import annotations

from schemas import ExperimentRoles, ExperimentSpec

_PAIR = ExperimentRoles.model_validate(
    {"source": "source", "target": "target", "scratch": "success_scratch", "class": "class"}
)
_TARGET = ExperimentRoles.model_validate(
    {"target": "target", "scratch": "success_scratch", "class": "class"}
)
_ROBOT = ExperimentRoles.model_validate({"target": "robot", "class": "class"})

#: Roles of the experiments registered before ``roles`` existed (data/, paper.yaml, the
#: producers), exactly those their claims were evaluated with.
LEGACY_ROLES: dict[str, ExperimentRoles] = {
    "embodiment.pairwise.v1": _PAIR,
    "embodiment.campaign.v1": _PAIR,
    "embodiment.samebody.v1": _PAIR,
    "embodiment.locomotion.v1": _PAIR,
    "embodiment.loo.v1": _TARGET,
    "embodiment.diversity.v1": _TARGET,
    "embodiment.expert.v1": _ROBOT,
    "embodiment.locomotion_expert.v1": _ROBOT,
    "embodiment.graphpolicy.v1": ExperimentRoles.model_validate(
        {"heldout": "heldout", "class": "class"}
    ),
    "synthetic.pairwise.v1": _PAIR,
    "synthetic.diversity.v1": ExperimentRoles(heldout="heldout"),
    "synthetic.diversity_uncontrolled.v1": ExperimentRoles(heldout="heldout"),
}

NO_ROLES = ExperimentRoles()
#: A legacy experiment's class where its target's entity has no ``class`` attribute (or
#: the claim's units do not name the target): this covariate, as before roles existed.
LEGACY_CLASS_COVARIATE = "target_class"


def roles_of(experiment: ExperimentSpec) -> ExperimentRoles:
    """The declared roles, else the legacy mapping's for its name (only the roles that
    name its own keys, measures and covariates), else none."""
    if experiment.roles is not None:
        return experiment.roles
    legacy = LEGACY_ROLES.get(experiment.name)
    if legacy is None:
        return NO_ROLES
    keys = set(experiment.unit_keys)
    kept = {
        role: getattr(legacy, role) if getattr(legacy, role) in keys else None
        for role in ("target", "source", "heldout")
    }
    kept["scratch"] = legacy.scratch if legacy.scratch in experiment.measures else None
    target = kept["target"] or kept["heldout"]
    readable = legacy.class_ in experiment.covariates or target in experiment.entities
    kept["class_"] = legacy.class_ if readable else None
    return ExperimentRoles(**kept)


def declared_by(experiment: ExperimentSpec, role: str) -> str:
    """Why ``roles.<role>`` is missing, for a warning or a refusal."""
    if experiment.roles is not None:
        return f"experiment {experiment.name!r} declares no roles.{role}"
    if experiment.name in LEGACY_ROLES:
        return f"the legacy roles of {experiment.name!r} have no {role}"
    return f"experiment {experiment.name!r} declares no roles"


def class_fallback(experiment: ExperimentSpec) -> str | None:
    """The covariate a legacy experiment's class falls back to; None for declared roles."""
    if (
        experiment.roles is None
        and experiment.name in LEGACY_ROLES
        and LEGACY_CLASS_COVARIATE in experiment.covariates
    ):
        return LEGACY_CLASS_COVARIATE
    return None
