"""In-memory ClaimData built from the synthetic generative models (planted effects)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from calibration.data import claim_data
from gate_service.claims import ClaimData
from producers.synthetic import (
    BODY_KIND,
    DIVERSITY,
    DIVERSITY_UNCONTROLLED,
    EXPERIMENTS,
    PAIRWISE,
    SAMEBODY,
)
from producers.synthetic.models import (
    DiversityConfig,
    PairwiseConfig,
    SameBodyConfig,
    diversity_row,
    pairwise_row,
    pairwise_world,
    samebody_row,
)
from schemas import ClaimEnvelope, ExperimentSpec
from schemas.claims import ClaimBase

SPECS = {spec.name: spec for spec in EXPERIMENTS}


def claim(**fields: Any) -> ClaimBase:
    """A validated ClaimSpec from keyword fields (name defaults to 'c')."""
    fields.setdefault("name", "c")
    return ClaimEnvelope.model_validate({"claim": fields}).claim  # type: ignore[return-value]


def from_rows(
    experiment: ExperimentSpec,
    rows: Iterable[
        tuple[Mapping[str, str], int | str | None, Mapping[str, Any], Mapping[str, Any]]
    ],
    entities: Mapping[str, Mapping[str, Mapping[str, Any]]] | None = None,
) -> ClaimData:
    """ClaimData from (unit, replicate, measures, covariates) rows, collapsed like the store."""
    return claim_data(experiment, rows, entities)


def pairwise(config: PairwiseConfig, *, bodies: Sequence[str] | None = None) -> ClaimData:
    world = pairwise_world(config)
    names = world.bodies if bodies is None else tuple(bodies)
    rows = []
    for s in names:
        for t in names:
            if s == t:
                continue
            for seed in range(config.seeds):
                values = pairwise_row(config, s, t, seed)
                rows.append(
                    ({"source": s, "target": t}, seed, values["measures"], values["covariates"])
                )
    entities = {
        BODY_KIND: {
            b: {
                "class": world.classes[b],
                "features": {f"f{i}": v for i, v in enumerate(world.features[b])},
            }
            for b in world.bodies
        }
    }
    return from_rows(SPECS[PAIRWISE], rows, entities)  # type: ignore[arg-type]


def diversity(config: DiversityConfig) -> ClaimData:
    name = DIVERSITY if config.volume_controlled else DIVERSITY_UNCONTROLLED
    rows = [
        ({"heldout": f"h{h}", "k": str(k)}, seed, *diversity_row(config, f"h{h}", k, seed).values())
        for h in range(config.heldouts)
        for k in config.ks
        for seed in range(config.seeds)
    ]
    return from_rows(SPECS[name], rows)  # type: ignore[arg-type]


def samebody(config: SameBodyConfig) -> ClaimData:
    rows = [
        ({"seed": str(seed)}, None, *samebody_row(config, seed).values())
        for seed in range(config.seeds)
    ]
    return from_rows(SPECS[SAMEBODY], rows)  # type: ignore[arg-type]


ORACLE = ExperimentSpec.model_validate(
    {
        "name": "oracle.v1",
        "unit_keys": ["heldout"],
        "replicate_key": "seed",
        "measures": {
            "gain": {"type": "real"},
            "success_scratch": {"type": "proportion", "trials": "n_eval"},
            "n_eval": {"type": "count"},
        },
        "covariates": {"fold": "category"},
        "entities": {"heldout": BODY_KIND},
        "roles": {"heldout": "heldout", "scratch": "success_scratch", "class": "class"},
    }
)


def oracle(n_bodies: int = 24, *, seeds: int = 3, noise: float = 0.05) -> ClaimData:
    """Leave-one-body-out gain that is set by class alone (arms gain most): paper §4.2."""
    world = pairwise_world(PairwiseConfig(n_bodies=n_bodies))
    rng = np.random.default_rng(0)
    rows = []
    for index, body in enumerate(world.bodies):
        arm = world.classes[body] == "arm"
        for seed in range(seeds):
            measures = {
                "gain": (0.4 if arm else 0.05) + float(rng.normal(0, noise)),
                "success_scratch": 0.12 if arm else 0.6,
                "n_eval": 50,
            }
            rows.append(({"heldout": body}, seed, measures, {"fold": f"f{index % 4}"}))
    entities = {
        BODY_KIND: {
            b: {
                "class": world.classes[b],
                "features": {f"f{i}": v for i, v in enumerate(world.features[b])},
            }
            for b in world.bodies
        }
    }
    return from_rows(ORACLE, rows, entities)


CROSSED = {"scheme": "crossed", "keys": ["source", "target"]}


def distance_law(**fields: Any) -> ClaimBase:
    """The pairwise distance law (negative Spearman, crossed bootstrap, 1,000 draws) on
    the synthetic pairwise experiment; ``fields`` override."""
    base: dict[str, Any] = dict(
        kind="association",
        experiment=PAIRWISE,
        outcome="transfer_gain",
        x={"covariate": "distance"},
        direction="negative",
        n_boot=1000,
        bootstrap=CROSSED,
        # the tests read the pairs crossed on purpose (the design's scheme is shared)
        scheme_exception="the test exercises this scheme on the synthetic pairs",
    )
    return claim(**{**base, **fields})


def distance_world(slope: float, **config: Any) -> ClaimData:
    """Eight bodies, two seeds, a distance slope and pair interactions of sd 0.2."""
    return pairwise(
        PairwiseConfig(n_bodies=8, seeds=2, distance_slope=slope, interaction_sd=0.2, **config)
    )
