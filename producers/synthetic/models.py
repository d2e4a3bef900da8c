"""Generative models with planted effects, for tests and the calibration study.

Every model is a frozen config plus pure functions of it. Unit-level effects come
from ``dataset_seed`` (so every work item of one dataset sees the same bodies and
effects); replicate noise comes from a generator seeded by (dataset_seed, unit,
replicate), so each row is reproducible on its own, in any process, in any order.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

CLASSES = ("arm", "quadruped", "humanoid")
#: Class shifts of logit scratch success: arms start hard, locomotors easy (paper §4.2).
CLASS_SHIFT = {"arm": -1.5, "quadruped": 0.6, "humanoid": 0.3}


def _rng(*parts: object) -> np.random.Generator:
    digest = hashlib.sha256("/".join(map(str, parts)).encode()).digest()
    return np.random.default_rng(int.from_bytes(digest[:8], "little"))


def _logistic(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-x))


@dataclass(frozen=True)
class PairwiseConfig:
    """Crossed source × target design: logit success = target + source + pair + slope·distance."""

    n_bodies: int = 12
    seeds: int = 3
    n_eval: int = 50
    target_sd: float = 0.8
    source_sd: float = 0.0
    interaction_sd: float = 0.0
    #: planted slope of logit transfer success on centred morphology distance
    distance_slope: float = 0.0
    #: seed-level noise on the logit scale; small next to interaction_sd = pseudo-replication
    seed_sd: float = 0.05
    dataset_seed: int = 0


@dataclass(frozen=True)
class PairwiseWorld:
    bodies: tuple[str, ...]
    classes: dict[str, str]
    features: dict[str, tuple[float, ...]]
    target_logit: dict[str, float]
    source_effect: dict[str, float]
    mean_distance: float


@lru_cache(maxsize=64)
def pairwise_world(config: PairwiseConfig) -> PairwiseWorld:
    rng = _rng("pairwise", config.dataset_seed)
    bodies = tuple(f"b{i:02d}" for i in range(config.n_bodies))
    classes = {b: CLASSES[i % len(CLASSES)] for i, b in enumerate(bodies)}
    offsets = {c: rng.normal(0, 2.0, 3) for c in CLASSES}
    features = {
        b: tuple(float(v) for v in offsets[classes[b]] + rng.normal(0, 1, 3)) for b in bodies
    }
    target_logit = {
        b: CLASS_SHIFT[classes[b]] + float(rng.normal(0, config.target_sd)) for b in bodies
    }
    source_effect = {b: float(rng.normal(0, config.source_sd)) for b in bodies}
    distances = [distance(features[s], features[t]) for s in bodies for t in bodies if s != t]
    return PairwiseWorld(
        bodies, classes, features, target_logit, source_effect, float(np.mean(distances))
    )


def distance(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    return float(np.linalg.norm(np.subtract(a, b)))


def pairwise_row(config: PairwiseConfig, source: str, target: str, seed: int) -> dict[str, object]:
    """One (source, target, seed) row: measures and covariates, as wire-ready values."""
    world = pairwise_world(config)
    d = distance(world.features[source], world.features[target])
    pair = float(_rng("pair", config.dataset_seed, source, target).normal(0, config.interaction_sd))
    noise = float(_rng("seed", config.dataset_seed, source, target, seed).normal(0, config.seed_sd))
    # the target's own scratch run is shared by all of its sources (one per target and seed)
    scratch_rng = _rng("scratch", config.dataset_seed, target, seed)
    p_scratch = _logistic(world.target_logit[target])
    scratch = int(scratch_rng.binomial(config.n_eval, p_scratch)) / config.n_eval
    logit = (
        world.target_logit[target]
        + world.source_effect[source]
        + pair
        + config.distance_slope * (d - world.mean_distance)
        + noise
    )
    transfer_rng = _rng("transfer", config.dataset_seed, source, target, seed)
    transfer = int(transfer_rng.binomial(config.n_eval, _logistic(logit))) / config.n_eval
    return {
        "measures": {
            "success_transfer": transfer,
            "success_scratch": scratch,
            "transfer_gain": transfer - scratch,
            "n_eval": config.n_eval,
        },
        "covariates": {
            "distance": round(d, 6),
            "class_match": world.classes[source] == world.classes[target],
            "source_class": world.classes[source],
            "target_class": world.classes[target],
        },
    }


@dataclass(frozen=True)
class DiversityConfig:
    """Held-out bodies × number of source bodies k. Success rises with log volume and,
    when planted, with log k at fixed volume."""

    heldouts: int = 7
    ks: tuple[int, ...] = (1, 2, 3, 6)
    seeds: int = 3
    n_eval: int = 50
    budget: int = 60
    #: True: total episodes fixed at ``budget``; False: k · budget (volume grows with k)
    volume_controlled: bool = True
    volume_effect: float = 0.5
    diversity_effect: float = 0.0
    heldout_sd: float = 0.6
    seed_sd: float = 0.1
    dataset_seed: int = 0


def diversity_row(config: DiversityConfig, heldout: str, k: int, seed: int) -> dict[str, object]:
    base = float(_rng("heldout", config.dataset_seed, heldout).normal(-0.3, config.heldout_sd))
    total = config.budget if config.volume_controlled else config.budget * k
    logit = (
        base
        + config.volume_effect * math.log(total / config.budget)
        + config.diversity_effect * math.log(k)
        + float(_rng("dseed", config.dataset_seed, heldout, k, seed).normal(0, config.seed_sd))
    )
    successes = int(
        _rng("deval", config.dataset_seed, heldout, k, seed).binomial(
            config.n_eval, _logistic(logit)
        )
    )
    return {
        "measures": {
            "success_fewshot": successes / config.n_eval,
            "n_eval": config.n_eval,
            "total_episodes": total,
        },
        "covariates": {},
    }


@dataclass(frozen=True)
class SameBodyConfig:
    """Per training seed: transfer gain to the same body and to other bodies."""

    seeds: int = 10
    same_effect: float = 0.07
    cross_mean: float = 0.05
    sd: float = 0.03
    dataset_seed: int = 0


def samebody_row(config: SameBodyConfig, seed: int) -> dict[str, object]:
    rng = _rng("samebody", config.dataset_seed, seed)
    cross = config.cross_mean + float(rng.normal(0, config.sd))
    same = cross + config.same_effect + float(rng.normal(0, config.sd))
    return {"measures": {"gain_same": same, "gain_cross": cross}, "covariates": {}}
