"""Calibration of looks for the kinds beside association and contrast (issue 27).

The spending gives each look a level far below alpha (the open-ended default's look k
at 6 alpha / (pi^2 k^2), one-sided 0.0038 at look 2 and 0.00015 at look 10;
O'Brien-Fleming's early looks below 1e-4), and the look inherits the validity of the
kind's own test there: the iid association's percentile interval alone broke it
(`calibration.sequential`). Here the same peeking design, 10 looks of 8 iid units
(n = 8, ..., 80), counted a pass at any look, one-sided nominal 0.025, for:

- ``beats_baseline``: the least favourable null of its intersection-union test. The
  claim's covariate x and the target's scratch success are equally good noisy copies
  of what drives the outcome (each correlates 0.5 with y), so the claim does not beat
  ``scratch_only`` (true gap 0); the zero baseline is far below. Decided by the
  percentile interval of the minimum Spearman gap (iid).
- ``best_of``: 3 candidates (ridge on c0, ridge on c1, ridge on both; leave-one-unit-
  out) on covariates of pure noise; the best is tested at the Bonferroni level
  look_alpha / 3 by its percentile interval.
- ``flatness``: curves of 4 points (x = 0, 1, 2, 3) with y ~ N(0, 1) independent of x
  (none flat): the mean within-curve Spearman is 0; decided by the t interval over
  the curves (below 60 curves). A unit of the look's design is a curve: 8 curves a
  batch.

Each under the open-ended default (``.open_ended``) and under ``plan: {units: 80}``,
``sequential: {looks: 10, spending: obrien_fleming}`` (``.obrien_fleming``). Each look
is the service's own (`calibration.sequential.run_looks`).

Over 10 looks the union bound leaves slack (a rule valid at every look passes well
below 0.025), so a test that undercovers only at small levels shows there weakly.
``.small_level`` tests it where it matters: one test at the open-ended default's look-2
level, two-sided 6 x 0.05 / (4 pi^2) = 0.0076 (``sequential: {looks: 1}`` at that
alpha, what a look does), on the second batch (16 units or curves), counted: a pass
(nominal one-sided 0.0038), over 2,000 datasets.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from gate_service.claims import ClaimData, evaluate_claim
from schemas import ClaimSpec, ExperimentSpec

from . import Scenario
from .data import Row, claim_data, claim_spec
from .sequential import ALPHA, BATCH, BOUND, LOOKS, N_BOOT, run_looks

N = LOOKS * BATCH
#: the open-ended default's two-sided level at look 2, and the datasets that resolve it
SMALL_ALPHA = 6.0 * ALPHA / (math.pi**2 * 4)
SMALL_DATASETS = 2_000
#: one-sided 0.025 plus three binomial standard errors at 100 datasets
BOUND_100 = 0.072
#: one-sided SMALL_ALPHA / 2 plus three binomial standard errors at SMALL_DATASETS
SMALL_BOUND = SMALL_ALPHA / 2 + 3 * math.sqrt(
    SMALL_ALPHA / 2 * (1 - SMALL_ALPHA / 2) / SMALL_DATASETS
)
RULES: dict[str, dict[str, Any]] = {
    "open_ended": {},
    "obrien_fleming": {
        "plan": {"units": N},
        "sequential": {"looks": LOOKS, "spending": "obrien_fleming"},
    },
}
#: a point on each of the flatness scenario's curves
CURVE_X = (0.0, 1.0, 2.0, 3.0)

TARGETS = ExperimentSpec.model_validate(
    {
        "name": "calibration.looks.targets",
        "description": "one unit per target: an outcome, a scratch success, three covariates",
        "unit_keys": ["target"],
        "measures": {"y": {"type": "real"}, "success_scratch": {"type": "real"}},
        "covariates": {"x": "real", "c0": "real", "c1": "real"},
        "roles": {"target": "target", "scratch": "success_scratch"},
    }
)
CURVES = ExperimentSpec.model_validate(
    {
        "name": "calibration.looks.curves",
        "description": "curves over an ordered factor x, one unit per (curve, x)",
        "unit_keys": ["curve", "x"],
        "measures": {"y": {"type": "real"}},
        "covariates": {"level": "real"},
    }
)


def beats_baseline_spec(**rule: Any) -> ClaimSpec:
    rule = {"alpha": ALPHA, **rule}
    return claim_spec(
        name="looks-beats-baseline",
        kind="beats_baseline",
        experiment=TARGETS.name,
        outcome="y",
        predictor={"covariate": "x"},
        baselines=["scratch_only"],
        n_boot=N_BOOT,
        **rule,
    )


def best_of_spec(**rule: Any) -> ClaimSpec:
    rule = {"alpha": ALPHA, **rule}
    return claim_spec(
        name="looks-best-of",
        kind="best_of",
        experiment=TARGETS.name,
        outcome="y",
        candidates=[
            {"model": "ridge", "features": ["c0"], "label": "c0"},
            {"model": "ridge", "features": ["c1"], "label": "c1"},
            {"model": "ridge", "features": ["c0", "c1"], "label": "both"},
        ],
        n_boot=N_BOOT,
        **rule,
    )


def flatness_spec(**rule: Any) -> ClaimSpec:
    rule = {"alpha": ALPHA, **rule}
    return claim_spec(
        name="looks-flatness",
        kind="flatness",
        experiment=CURVES.name,
        outcome="y",
        x="level",
        curve_by="curve",
        n_boot=N_BOOT,
        **rule,
    )


def target_looks(rng: np.random.Generator, upto: int) -> list[ClaimData]:
    """The first `upto` of the 10 growing datasets of one trial (the draws are those of
    all 10): x and scratch equally good copies of the driver (the tied null of
    beats_baseline), c0 and c1 pure noise (best_of's null)."""
    driver = rng.standard_normal(N)
    y = driver + rng.standard_normal(N)
    x = driver + rng.standard_normal(N)
    scratch = driver + rng.standard_normal(N)
    c = rng.standard_normal((2, N))
    rows: list[Row] = [
        (
            {"target": f"t{i:03d}"},
            None,
            {"y": float(y[i]), "success_scratch": float(scratch[i])},
            {"x": float(x[i]), "c0": float(c[0, i]), "c1": float(c[1, i])},
        )
        for i in range(N)
    ]
    return [claim_data(TARGETS, rows[: BATCH * (k + 1)]) for k in range(upto)]


def curve_looks(rng: np.random.Generator, upto: int) -> list[ClaimData]:
    """The first `upto` of the 10 growing datasets of one flatness trial: 8 new curves a
    look, y ~ N(0, 1) independent of x."""
    y = rng.standard_normal((N, len(CURVE_X)))
    rows: list[Row] = [
        ({"curve": f"c{i:03d}", "x": str(j)}, None, {"y": float(y[i, j])}, {"level": level})
        for i in range(N)
        for j, level in enumerate(CURVE_X)
    ]
    per = len(CURVE_X)
    return [claim_data(CURVES, rows[: BATCH * per * (k + 1)]) for k in range(upto)]


#: a trial's growing datasets: the first `upto` of the 10 looks
Looks = Callable[[np.random.Generator, int], list[ClaimData]]


def _passed(spec: ClaimSpec, looks: Looks) -> Callable[[np.random.Generator], bool]:
    def trial(rng: np.random.Generator) -> bool:
        return any(e.verdict == "pass" for e in run_looks(spec, looks(rng, LOOKS)))

    return trial


def _small_level(spec: ClaimSpec, looks: Looks) -> Callable[[np.random.Generator], bool]:
    def trial(rng: np.random.Generator) -> bool:
        # only the second look is tested: the later ones are drawn, never built
        return evaluate_claim(spec, looks(rng, 2)[1]).verdict == "pass"

    return trial


KINDS: dict[str, tuple[Callable[..., ClaimSpec], Looks]]
KINDS = {
    "beats_baseline": (beats_baseline_spec, target_looks),
    "best_of": (best_of_spec, target_looks),
    "flatness": (flatness_spec, curve_looks),
}

SCENARIOS: list[Scenario] = [
    Scenario(
        name=f"sequential_kinds.{kind}.{rule}",
        description=f"{kind} on a null, {LOOKS} looks of {BATCH} iid units, rule {rule}; "
        "counted: a pass at any look",
        trial=_passed(make(**fields), looks),
        nominal=ALPHA / 2,
        # flatness's per-curve Spearmans cost 0.4 s of CPU a trial: 100 datasets
        bound=BOUND if kind != "flatness" else BOUND_100,
        fast_datasets=300 if kind != "flatness" else 100,
    )
    for kind, (make, looks) in KINDS.items()
    for rule, fields in RULES.items()
] + [
    Scenario(
        name=f"sequential_kinds.{kind}.small_level",
        description=f"{kind} on a null, one test at two-sided {SMALL_ALPHA:.4f} (the "
        f"open-ended look 2) on {2 * BATCH} units; counted: a pass",
        trial=_small_level(make(alpha=SMALL_ALPHA, sequential={"looks": 1}), looks),
        nominal=SMALL_ALPHA / 2,
        bound=SMALL_BOUND,
        fast_datasets=SMALL_DATASETS,
    )
    for kind, (make, looks) in KINDS.items()
]
