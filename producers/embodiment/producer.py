"""The embodiment producer: wraps the simulation and learning modules in the producer
protocol (DESIGN §8). Nothing here talks HTTP; the runner posts what ``run`` returns.

Experiments:

- ``embodiment.expert.v1``: the IK expert's success per body (the task is solvable).
- ``embodiment.pairwise.v1``: frozen-core BC transfer over ordered pairs (paper §4.3).
- ``embodiment.loo.v1``: the leave-one-morphology-out oracle (paper §4.2).
- ``embodiment.campaign.v1``, ``embodiment.diversity.v1``, ``embodiment.samebody.v1``:
  the seven-body campaign (§4.1), the diversity grid (§4.4) and the same-body control
  (§4.6), specified in ``experiments/``.
- ``embodiment.locomotion.v1`` and ``embodiment.locomotion_expert.v1``: frozen-core
  transfer on the quadrupeds' locomotion task (§4.5) and that task's expert per body.
- ``embodiment.graphpolicy.v1``: the equivariant graph policy's zero-shot success on each
  held-out fixed-base arm (§4.7).
- ``embodiment.samebody.v2`` and ``embodiment.arm_expert.v1``: the same-body control on
  the arm task (reach with gravity on, ``tasks/arm``) and that task's expert per arm.
- ``embodiment.samebody_quadruped.v1``, ``embodiment.samebody_humanoid.v1``: the same
  control on the quadrupeds' and the humanoids' class tasks (``experiments/samebody_class``);
  ``embodiment.samebody_quadruped.v2`` the quadrupeds' on the task-frame path, and
  ``embodiment.samebody.v3``-``v6`` the arm control's later designs.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Sequence
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from schemas import Entity, ExperimentSpec, ResultRow

from ..base import UnknownPlan, WorkItem
from .experiments import (
    campaign,
    diversity,
    graphpolicy,
    locomotion,
    pairwise,
    samebody,
    samebody_arm,
)
from .experiments.samebody_class import CONTROLS, DOSE_KEY, DOSE_NAME, DOSE_SPEC
from .sim.features import FEATURE_NAMES, feature_table, fit_normalisation
from .sim.robots import ROBOT_NAMES, ROBOTS, get_robot

VERSION = "0.1.0"
KIND = "morphology"
EXPERT = "embodiment.expert.v1"
PAIRWISE = pairwise.NAME
LOO = "embodiment.loo.v1"
CAMPAIGN, DIVERSITY, SAMEBODY = campaign.NAME, diversity.NAME, samebody.NAME
LOCOMOTION, LOCOMOTION_EXPERT = locomotion.NAME, locomotion.EXPERT_NAME
GRAPHPOLICY = graphpolicy.NAME
SAMEBODY_ARM, ARM_EXPERT = samebody_arm.NAME, samebody_arm.EXPERT_NAME
_SUCCESS = {"type": "proportion", "trials": "n_eval"}
_CONTROL_KEYS = {control.name: key for key, control in CONTROLS.items()}
PHASE_LOG_ENV = "EMBODIMENT_PHASE_LOG"
"""When set to a file path, every worker appends one JSON line per item it finishes: its
process id, the item, the item's seconds and the process's cumulative per-phase seconds
(``transfer.phase_times``), so a run's phases can be summed over its workers."""

EXPERIMENTS = (
    ExperimentSpec.model_validate(
        {
            "name": EXPERT,
            "description": "damped least-squares IK expert on the reach task, per body",
            "unit_keys": ["robot"],
            "replicate_key": "seed",
            "measures": {
                "success": _SUCCESS,
                "n_eval": {"type": "count"},
                "mean_final_distance": {"type": "real"},
                "tolerance": {"type": "real"},
            },
            "covariates": {"robot_class": "category"},
            "entities": {"robot": KIND},
        }
    ),
    pairwise.SPEC,
    ExperimentSpec.model_validate(
        {
            "name": LOO,
            "description": "leave-one-morphology-out: conditioned multi-source pretraining on "
            "the other bodies, few-shot adaptation on the held-out one",
            "unit_keys": ["target"],
            "replicate_key": "seed",
            "measures": {
                "success_fewshot": _SUCCESS,
                "success_scratch": _SUCCESS,
                "transfer_gain": {"type": "real"},
                "n_eval": {"type": "count"},
            },
            "covariates": {"target_class": "category"},
            "entities": {"target": KIND},
        }
    ),
    campaign.SPEC,
    diversity.SPEC,
    samebody.SPEC,
    locomotion.SPEC,
    locomotion.EXPERT_SPEC,
    graphpolicy.SPEC,
    samebody_arm.SPEC,
    samebody_arm.EXPERT_SPEC,
    *(control.spec for control in CONTROLS.values()),
    DOSE_SPEC,
)


@cache
def suite_features() -> tuple[np.ndarray, np.ndarray]:
    """Raw ``(29, 13)`` features and their z-scores over the whole suite."""
    raw = feature_table(ROBOTS)
    return raw, fit_normalisation(raw).apply(raw)


def normalised(robot: str) -> np.ndarray:
    return suite_features()[1][ROBOT_NAMES.index(robot)]


def _load(plan: str) -> Any:
    from . import plans

    try:
        return plans.load_plan(plan)
    except plans.PlanError as exc:
        raise UnknownPlan(str(exc)) from exc


class EmbodimentProducer:
    name = "embodiment"
    version = VERSION

    def experiments(self) -> Sequence[ExperimentSpec]:
        return EXPERIMENTS

    def plans(self) -> Sequence[str]:
        from . import plans

        return plans.plan_names()

    def entities(self, plan: str) -> Sequence[Entity]:
        """All 29 bodies (normalisation is over the whole suite, whatever the plan uses)."""
        raw, z = suite_features()
        return tuple(
            Entity(
                kind=KIND,
                name=robot.name,
                attributes={
                    "class": robot.robot_class,
                    "base_type": robot.base_type,
                    "registry": robot.registry,
                    "features": dict(zip(FEATURE_NAMES, map(float, raw[i]), strict=True)),
                    "features_normalized": dict(zip(FEATURE_NAMES, map(float, z[i]), strict=True)),
                },
            )
            for i, robot in enumerate(ROBOTS)
        )

    def protocol(self, plan: str) -> dict[str, dict[str, Any]]:
        """What determines each experiment's rows besides the unit and seed: the task's
        version, the code's, and the budget (for leave-one-out, also the bodies the
        held-out one is pretrained on; for the diversity grid, the rule that draws each
        target's sources and the pool it draws from). A pair's row (pairwise, campaign,
        same-body) does not depend on the plan's other bodies, nor a diversity row on the
        plan's other targets or cells, so a larger plan at the same budget extends them."""
        from .tasks.reach.task import TASK_VERSION

        loaded = _load(plan)
        common = {"task": TASK_VERSION, "version": VERSION}
        out: dict[str, dict[str, Any]] = {EXPERT: {**common, "n_episodes": loaded.budget.n_eval}}
        if loaded.pairwise_seeds:
            out[PAIRWISE] = {**common, "budget": loaded.budget.to_dict()}
        if loaded.loo_seeds:
            out[LOO] = {
                **common,
                "budget": loaded.budget.to_dict(),
                "bodies": sorted(loaded.bodies),
            }
        if loaded.campaign_seeds:
            out[CAMPAIGN] = {**common, "budget": loaded.budget.to_dict()}
        if loaded.samebody_seeds:
            out[SAMEBODY] = {**common, "budget": loaded.budget.to_dict()}
        if loaded.locomotion_seeds:
            from .tasks.family import family

            moving = {"task": family(locomotion.TASK).version, "version": VERSION}
            out[LOCOMOTION] = {**moving, "budget": loaded.budget.to_dict()}
            out[LOCOMOTION_EXPERT] = {**moving, "n_episodes": loaded.budget.n_eval}
        if loaded.samebody_arm_seeds:
            from .tasks.family import family

            arm = {"task": family(samebody_arm.TASK).version, "version": VERSION}
            out[SAMEBODY_ARM] = {
                **arm,
                "budget": loaded.budget.to_dict(),
                "policy": dict(samebody_arm.protocol()),
            }
            out[ARM_EXPERT] = {**arm, "n_episodes": loaded.budget.n_eval}
        for key in loaded.control_seeds:
            from .tasks.family import family

            control = CONTROLS[key]
            out[control.name] = {
                "task": family(control.task).version,
                "version": VERSION,
                "budget": loaded.budget.to_dict(),
                "policy": control.protocol(),
            }
        if loaded.dose_seeds:
            from .tasks.family import family

            out[DOSE_NAME] = {
                "task": family("arm").version,
                "version": VERSION,
                "budget": loaded.budget.to_dict(),
                "policy": dict(samebody_arm.protocol()),
            }
        if loaded.graphpolicy_seeds:
            out[GRAPHPOLICY] = {
                **common,
                "budget": loaded.budget.to_dict(),
                "bodies": sorted(loaded.bodies),
                "policy": dict(graphpolicy.protocol()),
            }
        if loaded.diversity is not None:
            out[DIVERSITY] = {
                **common,
                "budget": loaded.budget.to_dict(),
                "sources": diversity.SOURCE_RULE,
                "pool": list(ROBOT_NAMES),
            }
        return out

    def resources(self) -> dict[str, float]:
        """One item reserves one CPU: an item is single-threaded MuJoCo and JAX on CPU."""
        return {"num_cpus": 1.0}

    def work(self, plan: str) -> Sequence[WorkItem]:
        from . import plans

        loaded = _load(plan)
        n_eval = loaded.budget.n_eval
        items = [
            WorkItem(EXPERT, {"robot": body}, 0, 0, {"n_episodes": n_eval})
            for body in loaded.bodies
        ]
        experiment = {
            "pairwise": PAIRWISE,
            "loo": LOO,
            "campaign": CAMPAIGN,
            "samebody": SAMEBODY,
            "diversity": DIVERSITY,
            "locomotion": LOCOMOTION,
            "graphpolicy": GRAPHPOLICY,
            "samebody_arm": SAMEBODY_ARM,
            **{key: control.name for key, control in CONTROLS.items()},
            DOSE_KEY: DOSE_NAME,
        }
        if loaded.locomotion_seeds:
            items += [
                WorkItem(LOCOMOTION_EXPERT, {"robot": body}, 0, 0, {"n_episodes": n_eval})
                for body in loaded.bodies
            ]
        if loaded.samebody_arm_seeds:
            items += [
                WorkItem(ARM_EXPERT, {"robot": body}, 0, 0, {"n_episodes": n_eval})
                for body in loaded.bodies
            ]
        items += [
            WorkItem(experiment[p.experiment], dict(p.unit), p.seed, p.seed, dict(p.params))
            for p in plans.plan_items(loaded)
        ]
        return items

    def run(self, item: WorkItem) -> list[ResultRow]:
        started = time.perf_counter()
        rows = self._run(item)
        log = os.environ.get(PHASE_LOG_ENV)
        if log:
            _log_phases(Path(log), item, time.perf_counter() - started)
        return rows

    def _run(self, item: WorkItem) -> list[ResultRow]:
        if item.experiment == EXPERT:
            measures, covariates = self._expert(item)
        elif item.experiment == PAIRWISE:
            measures, covariates = self._pairwise(item)
        elif item.experiment == LOO:
            measures, covariates = self._loo(item)
        elif item.experiment == CAMPAIGN:
            measures, covariates = self._pairwise(item, "campaign")
        elif item.experiment == SAMEBODY:
            measures, covariates = self._samebody(item)
        elif item.experiment == DIVERSITY:
            measures, covariates = self._diversity(item)
        elif item.experiment == LOCOMOTION:
            measures, covariates = self._pairwise(item, "locomotion")
        elif item.experiment == LOCOMOTION_EXPERT:
            measures, covariates = self._expert(item, "locomotion")
        elif item.experiment == SAMEBODY_ARM:
            measures, covariates = self._samebody(item, "samebody_arm")
        elif item.experiment == ARM_EXPERT:
            measures, covariates = self._expert(item, "arm")
        elif item.experiment in _CONTROL_KEYS:
            measures, covariates = self._samebody(item, _CONTROL_KEYS[item.experiment])
        elif item.experiment == DOSE_NAME:
            measures, covariates = self._dose(item)
        elif item.experiment == GRAPHPOLICY:
            measures, covariates = self._graphpolicy(item)
        else:
            raise ValueError(f"embodiment cannot run items of {item.experiment!r}")
        return [
            ResultRow(
                unit=item.unit, replicate=item.replicate, measures=measures, covariates=covariates
            )
        ]

    @staticmethod
    def _expert(item: WorkItem, task: str = "reach") -> tuple[dict[str, Any], dict[str, Any]]:
        """The expert's episodes on one body: the reach task's (``embodiment.expert.v1``,
        its radius as ``tolerance``), the locomotion task's (``success_radius``) or the arm
        task's (``embodiment.arm_expert.v1``, ``tolerance``)."""
        from .tasks.arm import episodes as holding
        from .tasks.locomotion import episodes as walking
        from .tasks.reach import episodes as reaching

        robot, n = item.unit["robot"], int(item.params["n_episodes"])
        runs: dict[str, Callable[..., Any]] = {
            "reach": reaching.run_expert_episodes,
            "locomotion": walking.run_expert_episodes,
            "arm": holding.run_expert_episodes,
        }
        stats = runs[task](robot, n, item.seed)
        radius = "success_radius" if task == "locomotion" else "tolerance"
        return (
            {
                "success": float(stats.success_rate),
                "n_eval": n,
                "mean_final_distance": float(stats.mean_final_distance),
                radius: float(stats.tolerance),
            },
            {"robot_class": get_robot(robot).robot_class},
        )

    @staticmethod
    def _graphpolicy(item: WorkItem) -> tuple[dict[str, Any], dict[str, Any]]:
        from . import plans

        sources = list(item.params["sources"])
        measures = plans.run_item(
            plans.PlanItem("graphpolicy", dict(item.unit), item.seed, dict(item.params))
        )
        features = {robot: normalised(robot) for robot in [item.unit["heldout"], *sources]}
        return dict(measures), graphpolicy.covariates(item.unit, sources, features)

    @staticmethod
    def _pairwise(item: WorkItem, kind: str = "pairwise") -> tuple[dict[str, Any], dict[str, Any]]:
        from . import plans

        source, target = item.unit["source"], item.unit["target"]
        measures = plans.run_item(
            plans.PlanItem(kind, dict(item.unit), item.seed, dict(item.params))
        )
        distance = float(np.linalg.norm(normalised(source) - normalised(target)))
        s_class, t_class = get_robot(source).robot_class, get_robot(target).robot_class
        return dict(measures), {
            "distance": round(distance, 9),
            "class_match": s_class == t_class,
            "source_class": s_class,
            "target_class": t_class,
        }

    @staticmethod
    def _loo(item: WorkItem) -> tuple[dict[str, Any], dict[str, Any]]:
        from . import plans

        features = {robot: normalised(robot) for robot in ROBOT_NAMES}
        measures = plans.run_item(
            plans.PlanItem("loo", dict(item.unit), item.seed, dict(item.params)), features
        )
        return dict(measures), {"target_class": get_robot(item.unit["target"]).robot_class}

    @classmethod
    def _samebody(
        cls, item: WorkItem, kind: str = "samebody"
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        measures, pair = cls._pairwise(item, kind)
        covariates = {
            "same_body": item.unit["source"] == item.unit["target"],
            "distance": pair["distance"],
            "source_class": pair["source_class"],
            "target_class": pair["target_class"],
        }
        return measures, covariates

    @staticmethod
    def _dose(item: WorkItem) -> tuple[dict[str, Any], dict[str, Any]]:
        from . import plans

        measures = plans.run_item(
            plans.PlanItem(DOSE_KEY, dict(item.unit), item.seed, dict(item.params))
        )
        return dict(measures), {
            "n_source_demos": float(item.unit["n_source"]),
            "target_class": get_robot(item.unit["target"]).robot_class,
        }

    @staticmethod
    def _diversity(item: WorkItem) -> tuple[dict[str, Any], dict[str, Any]]:
        from . import plans

        features = {robot: normalised(robot) for robot in ROBOT_NAMES}
        measures = plans.run_item(
            plans.PlanItem("diversity", dict(item.unit), item.seed, dict(item.params)), features
        )
        return dict(measures), diversity.covariates(item.unit)


def _log_phases(path: Path, item: WorkItem, seconds: float) -> None:
    from .policies.transfer import phase_times

    line = {
        "pid": os.getpid(),
        "experiment": item.experiment,
        "unit": item.unit,
        "seed": item.seed,
        "seconds": round(seconds, 3),
        "phases": {k: round(v, 3) for k, v in phase_times().items()},
    }
    with path.open("a") as out:  # one short line per write: appends do not interleave
        out.write(json.dumps(line) + "\n")
