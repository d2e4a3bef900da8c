"""The synthetic producer: generative models with planted effects, posted like real data.

Plans (``gate produce synthetic --plan NAME``), or a JSON file with the same fields:

- ``smoke``: a small null dataset of every experiment (seconds).
- ``null``: no planted effect anywhere, at paper-like sizes.
- ``planted``: a negative distance slope, source effects, a real diversity effect at fixed
  volume, and a same-body advantage.

A plan file may also set ``"pace_s"``: seconds each item waits before it returns, so
tests can watch a run in progress (it changes no row, so it is not part of the protocol).
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from schemas import Entity, ExperimentSpec, ResultRow

from ..base import UnknownPlan, WorkItem
from .models import (
    DiversityConfig,
    PairwiseConfig,
    SameBodyConfig,
    diversity_row,
    pairwise_row,
    pairwise_world,
    samebody_row,
)

VERSION = "0.1.0"
PAIRWISE = "synthetic.pairwise.v1"
DIVERSITY = "synthetic.diversity.v1"
DIVERSITY_UNCONTROLLED = "synthetic.diversity_uncontrolled.v1"
SAMEBODY = "synthetic.samebody.v1"
BODY_KIND = "synthetic_body"

_PROPORTION = {"type": "proportion", "trials": "n_eval"}
EXPERIMENTS = (
    ExperimentSpec.model_validate(
        {
            "name": PAIRWISE,
            "description": "synthetic crossed source x target transfer with planted effects",
            "unit_keys": ["source", "target"],
            "replicate_key": "seed",
            "measures": {
                "success_transfer": _PROPORTION,
                "success_scratch": _PROPORTION,
                "transfer_gain": {"type": "real"},
                "n_eval": {"type": "count"},
            },
            "covariates": {
                "distance": "real",
                "class_match": "bool",
                "source_class": "category",
                "target_class": "category",
            },
            "entities": {"source": BODY_KIND, "target": BODY_KIND},
        }
    ),
    *(
        ExperimentSpec.model_validate(
            {
                "name": name,
                "description": f"synthetic held-out few-shot success over k sources ({how})",
                "unit_keys": ["heldout", "k"],
                "replicate_key": "seed",
                "measures": {
                    "success_fewshot": {"type": "proportion", "trials": "n_eval"},
                    "n_eval": {"type": "count"},
                    "total_episodes": {"type": "count"},
                },
            }
        )
        for name, how in (
            (DIVERSITY, "total episodes fixed"),
            (DIVERSITY_UNCONTROLLED, "episodes grow with k"),
        )
    ),
    ExperimentSpec.model_validate(
        {
            "name": SAMEBODY,
            "description": "synthetic same-body vs cross-body transfer gain per training seed",
            "unit_keys": ["seed"],
            "measures": {"gain_same": {"type": "real"}, "gain_cross": {"type": "real"}},
        }
    ),
)


@dataclass(frozen=True)
class SyntheticPlan:
    pairwise: PairwiseConfig | None = field(default_factory=PairwiseConfig)
    diversity: DiversityConfig | None = field(default_factory=DiversityConfig)
    samebody: SameBodyConfig | None = field(default_factory=SameBodyConfig)
    pace_s: float = 0.0


PLANS: dict[str, SyntheticPlan] = {
    "smoke": SyntheticPlan(
        PairwiseConfig(n_bodies=6, seeds=2, n_eval=20),
        DiversityConfig(heldouts=4, ks=(1, 3, 6), seeds=2, n_eval=20),
        SameBodyConfig(seeds=6),
    ),
    "null": SyntheticPlan(
        PairwiseConfig(n_bodies=29, seeds=1, interaction_sd=0.3),
        DiversityConfig(),
        SameBodyConfig(same_effect=0.0),
    ),
    "planted": SyntheticPlan(
        PairwiseConfig(n_bodies=29, seeds=1, source_sd=0.3, distance_slope=-0.4),
        DiversityConfig(diversity_effect=0.4),
        SameBodyConfig(),
    ),
}


def load_plan(plan: str) -> SyntheticPlan:
    """A registered plan name, or a JSON file ``{"pairwise": {...}, "diversity": ...}``."""
    if plan in PLANS:
        return PLANS[plan]
    path = Path(plan)
    if not path.is_file():
        raise UnknownPlan(f"plan {plan!r}: not a plan of synthetic ({', '.join(PLANS)}) nor a file")
    data = json.loads(path.read_text())
    base = PLANS[data.pop("base", "smoke")]
    parts: dict[str, Any] = {}
    if "pace_s" in data:
        pace = data.pop("pace_s")
        if not isinstance(pace, (int, float)) or isinstance(pace, bool) or not 0 <= pace <= 60:
            raise UnknownPlan(f"plan {plan!r}: pace_s must be seconds in [0, 60], got {pace!r}")
        parts["pace_s"] = float(pace)
    for key, kind in (
        ("pairwise", PairwiseConfig),
        ("diversity", DiversityConfig),
        ("samebody", SameBodyConfig),
    ):
        if key in data:
            value = data.pop(key)
            current = getattr(base, key) or kind()
            parts[key] = None if value is None else replace(current, **_tuples(value))
    if data:
        raise UnknownPlan(f"plan {plan!r}: unknown fields {sorted(data)}")
    return replace(base, **parts)


def _tuples(values: dict[str, Any]) -> dict[str, Any]:
    return {k: tuple(v) if isinstance(v, list) else v for k, v in values.items()}


class SyntheticProducer:
    name = "synthetic"
    version = VERSION

    def experiments(self) -> Sequence[ExperimentSpec]:
        return EXPERIMENTS

    def plans(self) -> Sequence[str]:
        return tuple(PLANS)

    def entities(self, plan: str) -> Sequence[Entity]:
        config = load_plan(plan).pairwise
        if config is None:
            return ()
        world = pairwise_world(config)
        return tuple(
            Entity(
                kind=BODY_KIND,
                name=body,
                attributes={
                    "class": world.classes[body],
                    "features": {f"f{i}": v for i, v in enumerate(world.features[body])},
                },
            )
            for body in world.bodies
        )

    def protocol(self, plan: str) -> dict[str, dict[str, Any]]:
        """Each experiment's generative model (its config) and this code's version."""
        out: dict[str, dict[str, Any]] = {}
        for item in self.work(plan):
            out.setdefault(item.experiment, {"version": VERSION, "config": item.params["config"]})
        return out

    def work(self, plan: str) -> Sequence[WorkItem]:
        spec = load_plan(plan)
        items: list[WorkItem] = []
        if spec.pairwise is not None:
            config = asdict(spec.pairwise)
            bodies = pairwise_world(spec.pairwise).bodies
            items += [
                WorkItem(PAIRWISE, {"source": s, "target": t}, seed, seed, {"config": config})
                for s in bodies
                for t in bodies
                if s != t
                for seed in range(spec.pairwise.seeds)
            ]
        if spec.diversity is not None:
            for name, controlled in ((DIVERSITY, True), (DIVERSITY_UNCONTROLLED, False)):
                config = asdict(replace(spec.diversity, volume_controlled=controlled))
                items += [
                    WorkItem(
                        name, {"heldout": f"h{h}", "k": str(k)}, seed, seed, {"config": config}
                    )
                    for h in range(spec.diversity.heldouts)
                    for k in spec.diversity.ks
                    for seed in range(spec.diversity.seeds)
                ]
        if spec.samebody is not None:
            config = asdict(spec.samebody)
            items += [
                WorkItem(SAMEBODY, {"seed": str(seed)}, None, seed, {"config": config})
                for seed in range(spec.samebody.seeds)
            ]
        if spec.pace_s:
            items = [replace(i, params={**i.params, "pace_s": spec.pace_s}) for i in items]
        return items

    def run(self, item: WorkItem) -> list[ResultRow]:
        time.sleep(float(item.params.get("pace_s", 0.0)))
        config = _tuples(item.params["config"])
        seed = int(item.seed)
        if item.experiment == PAIRWISE:
            values = pairwise_row(
                PairwiseConfig(**config), item.unit["source"], item.unit["target"], seed
            )
        elif item.experiment in (DIVERSITY, DIVERSITY_UNCONTROLLED):
            values = diversity_row(
                DiversityConfig(**config), item.unit["heldout"], int(item.unit["k"]), seed
            )
        elif item.experiment == SAMEBODY:
            values = samebody_row(SameBodyConfig(**config), seed)
        else:
            raise ValueError(f"synthetic cannot run items of {item.experiment!r}")
        return [
            ResultRow(
                unit=item.unit,
                replicate=item.replicate,
                measures=values["measures"],  # type: ignore[arg-type]
                covariates=values["covariates"],  # type: ignore[arg-type]
            )
        ]
