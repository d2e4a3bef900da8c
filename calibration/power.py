"""Calibration of the reported power (`Evaluation.power`): is the mde detected 80% of the time?

For each design, an effect equal to the mde the gate reports is planted and the
gate's own pass rate is simulated. "Equal" means the expected estimate equals
the mde: the generating slope is calibrated (bisection on the mean point
estimate over a fixed set of datasets) so that E[estimate] = mde, and the mde is
the mean the gate reports on pilot datasets at that effect (one fixed-point
step from the null). The counted event is a miss (the claim does not pass): at
the mde the miss rate should be 1 - 0.8 = 0.2; the tests accept power in
[0.65, 0.92], i.e. a miss rate in [0.08, 0.35].

Designs (n_boot 1000 in the scenarios; the gate's decision rule is unchanged):
- ``crossed``: 29 bodies, all 812 ordered (source, target) pairs; x = source +
  target effects + noise (like a morphology distance), y = slope * x + source
  + target effects + noise; association (Spearman, positive) under the crossed
  bootstrap over source x target. ``crossed12``: the same with 12 bodies (132
  pairs), the tests' fast variant.
- ``cluster``: 30 clusters of 10 units; x and y each with a cluster effect;
  association (Spearman, positive) under the cluster bootstrap.
- ``contrast``: 20 iid paired differences d ~ N(delta, 1); a contrast (greater,
  the iid t interval, which also needs the sign-flip test and the skewness guard);
  ``contrast15`` and ``contrast30`` the same at 15 and 30 pairs. Their mde is the
  simulated one of `calibration.contrast_mde`, and its power must lie in [0.78,
  0.85] (issue 25 #5): `CONTRAST_MISS` as a miss rate.

``.before`` plants the mde of the old formula instead (the iid Pearson Fisher-z
tanh((z_0.975 + z_0.8) / sqrt(n - 3)) for correlations, (t_0.975 + t_0.8) sd / sqrt(n)
with t on n - 1 df for the contrast, sd = 1 its expected value) and runs the same
gate: for the crossed and cluster designs its power is far below 0.8.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np
from scipy import stats

from gate_service.claims import ClaimData, evaluate_claim
from schemas import ClaimSpec, ExperimentSpec

from . import Scenario
from .data import Row, claim_data, claim_spec

N_BOOT = 1000
POWER = 0.8
#: accepted power at the reported mde: [0.65, 0.92], as a miss rate [0.08, 0.35]
MISS_BOUND = 0.35
MISS_FLOOR = 0.08
#: the contrast's honest-mde band (issue 25 #5): power in [0.78, 0.85] as a miss rate
CONTRAST_MISS = (0.15, 0.22)
PILOT_DATASETS = 60
CALIBRATION_DATASETS = 200
Z = float(stats.norm.ppf(0.975) + stats.norm.ppf(POWER))


Arrays = tuple[np.ndarray, ...]


@dataclass(frozen=True)
class Design:
    """A generative design: arrays at a slope, their ClaimData, the claim, the point estimate."""

    name: str
    n: int
    spec: ClaimSpec
    simulate: Callable[[np.random.Generator, float], Arrays]
    data: Callable[[Arrays], ClaimData]
    estimate: Callable[[Arrays], float]
    old_mde: float


# ---------------------------------------------------------------- crossed pairs

CROSSED = ExperimentSpec.model_validate(
    {
        "name": "calibration.power.crossed",
        "description": "ordered pairs of 29 bodies",
        "unit_keys": ["source", "target"],
        "measures": {"y": {"type": "real"}},
        "covariates": {"x": "real"},
    }
)
BODIES = 29


def _crossed_design(bodies: int) -> tuple[Callable[..., Arrays], Callable[[Arrays], ClaimData]]:
    """Simulator and ClaimData builder of all ordered pairs of `bodies` bodies."""
    source, target = np.array([(s, t) for s in range(bodies) for t in range(bodies) if s != t]).T

    def simulate(rng: np.random.Generator, slope: float) -> Arrays:
        u, v = rng.normal(0, 1, bodies), rng.normal(0, 1, bodies)
        a, b = rng.normal(0, 1, bodies), rng.normal(0, 1, bodies)
        x = u[source] + v[target] + rng.normal(0, 0.5, source.size)
        y = slope * x + a[source] + b[target] + rng.normal(0, 1, source.size)
        return x, y

    def data(arrays: Arrays) -> ClaimData:
        x, y = arrays
        rows = [
            ({"source": f"b{s}", "target": f"b{t}"}, None, {"y": float(yi)}, {"x": float(xi)})
            for s, t, xi, yi in zip(source, target, x, y, strict=True)
        ]
        return claim_data(CROSSED, rows)

    return simulate, data


# ---------------------------------------------------------------- one-way clusters

CLUSTERED = ExperimentSpec.model_validate(
    {
        "name": "calibration.power.cluster",
        "description": "units nested in clusters",
        "unit_keys": ["cluster", "item"],
        "measures": {"y": {"type": "real"}},
        "covariates": {"x": "real"},
    }
)
CLUSTERS, PER_CLUSTER = 30, 10


CLUSTER = np.repeat(np.arange(CLUSTERS), PER_CLUSTER)


def _clustered(rng: np.random.Generator, slope: float) -> Arrays:
    x = rng.normal(0, 1, CLUSTERS)[CLUSTER] + rng.normal(0, 0.7, CLUSTER.size)
    y = slope * x + rng.normal(0, 1, CLUSTERS)[CLUSTER] + rng.normal(0, 1, CLUSTER.size)
    return x, y


def _clustered_data(arrays: Arrays) -> ClaimData:
    x, y = arrays
    rows = [
        ({"cluster": f"c{c}", "item": str(i)}, None, {"y": float(yi)}, {"x": float(xi)})
        for i, (c, xi, yi) in enumerate(zip(CLUSTER, x, y, strict=True))
    ]
    return claim_data(CLUSTERED, rows)


def _spearman(arrays: Arrays) -> float:
    return float(stats.spearmanr(arrays[0], arrays[1]).statistic)


# ---------------------------------------------------------------- iid contrast

PAIRED = ExperimentSpec.model_validate(
    {
        "name": "calibration.power.contrast",
        "description": "paired measures per seed",
        "unit_keys": ["seed"],
        "measures": {"a": {"type": "real"}, "b": {"type": "real"}},
    }
)
PAIRS = 20
#: The contrast designs' n: 20 (``contrast``), and 15 and 30 (``contrast15``, ``contrast30``).
CONTRAST_PAIRS = (15, 20, 30)


def _paired_of(pairs: int) -> Callable[[np.random.Generator, float], Arrays]:
    def simulate(rng: np.random.Generator, delta: float) -> Arrays:
        return (rng.normal(delta, 1.0, pairs),)

    return simulate


def _paired_data(arrays: Arrays) -> ClaimData:
    rows: list[Row] = [
        ({"seed": str(i)}, None, {"a": float(d), "b": 0.0}, {}) for i, d in enumerate(arrays[0])
    ]
    return claim_data(PAIRED, rows)


def _mean_difference(arrays: Arrays) -> float:
    return float(np.mean(arrays[0]))


def _fisher(n: int) -> float:
    return math.tanh(Z / math.sqrt(n - 3))


def _association(name: str, experiment: ExperimentSpec, bootstrap: dict[str, object]) -> ClaimSpec:
    return claim_spec(
        kind="association",
        experiment=experiment.name,
        outcome="y",
        x={"covariate": "x"},
        metric="spearman",
        direction="positive",
        bootstrap=bootstrap,
        # the crossed mde is what is calibrated here (the pairs' design scheme is shared)
        scheme_exception="calibration of the stated scheme's mde",
        n_boot=N_BOOT,
        name=name,
    )


SMALL_BODIES = 12


def _contrast_name(pairs: int) -> str:
    return "contrast" if pairs == PAIRS else f"contrast{pairs}"


def _t_formula(pairs: int) -> float:
    """(t_0.975 + t_0.8) on pairs - 1 df: the old contrast mde in units of sd / sqrt(n)."""
    return float(stats.t.ppf(0.975, pairs - 1) + stats.t.ppf(POWER, pairs - 1))


def _crossed(name: str, bodies: int) -> Design:
    simulate, data = _crossed_design(bodies)
    spec = _association(name, CROSSED, {"scheme": "crossed", "keys": ["source", "target"]})
    n = bodies * (bodies - 1)
    return Design(name, n, spec, simulate, data, _spearman, _fisher(n))


DESIGNS = {
    "crossed": _crossed("crossed", BODIES),
    "crossed12": _crossed("crossed12", SMALL_BODIES),
    "cluster": Design(
        "cluster",
        CLUSTERS * PER_CLUSTER,
        _association("cluster", CLUSTERED, {"scheme": "cluster", "keys": ["cluster"]}),
        _clustered,
        _clustered_data,
        _spearman,
        _fisher(CLUSTERS * PER_CLUSTER),
    ),
    **{
        _contrast_name(pairs): Design(
            _contrast_name(pairs),
            pairs,
            claim_spec(
                kind="contrast",
                experiment=PAIRED.name,
                measures=["a", "b"],
                direction="greater",
                n_boot=N_BOOT,
                name="contrast",
            ),
            _paired_of(pairs),
            _paired_data,
            _mean_difference,
            _t_formula(pairs) / math.sqrt(pairs),
        )
        for pairs in CONTRAST_PAIRS
    },
}


# ---------------------------------------------------------------- planting the mde


def mean_estimate(design: Design, slope: float, datasets: int = CALIBRATION_DATASETS) -> float:
    """E[estimate] at `slope`, over a fixed set of datasets (common random numbers)."""
    rng = np.random.default_rng([7, design.n])
    return float(np.mean([design.estimate(design.simulate(rng, slope)) for _ in range(datasets)]))


def slope_for(design: Design, effect: float) -> float:
    """The generating slope whose mean estimate equals `effect` (bisection)."""
    if design.name.startswith("contrast"):
        return effect  # the mean difference is unbiased for delta
    low, high = 0.0, 1.0
    while mean_estimate(design, high) < effect:
        low, high = high, 2.0 * high
    for _ in range(20):
        middle = 0.5 * (low + high)
        if mean_estimate(design, middle) < effect:
            low = middle
        else:
            high = middle
    return 0.5 * (low + high)


def reported_mde(design: Design, slope: float, datasets: int = PILOT_DATASETS) -> float:
    """The mean mde the gate reports on pilot datasets at `slope`."""
    rng = np.random.default_rng([11, design.n])
    values = []
    for _ in range(datasets):
        power = evaluate_claim(design.spec, design.data(design.simulate(rng, slope))).power
        if power is None or power.mde is None:
            raise RuntimeError(f"{design.name}: the gate reported no mde ({power})")
        values.append(power.mde)
    return float(np.mean(values))


@dataclass(frozen=True)
class Planted:
    """An effect planted at an mde: the mde, the slope that makes it the mean estimate."""

    mde: float
    slope: float


@cache
def planted(design_name: str, rule: str) -> Planted:
    """The planted effect of a design: the gate's reported mde (``after``) or the old
    formula's (``before``), and its slope."""
    design = DESIGNS[design_name]
    if rule == "before":
        return Planted(design.old_mde, slope_for(design, design.old_mde))
    mde = reported_mde(design, 0.0)
    mde = reported_mde(design, slope_for(design, mde))  # the mde at the planted effect
    return Planted(mde, slope_for(design, mde))


def _trial(design_name: str, rule: str) -> Callable[[np.random.Generator], bool]:
    design = DESIGNS[design_name]

    def trial(rng: np.random.Generator) -> bool:
        slope = planted(design_name, rule).slope
        data = design.data(design.simulate(rng, slope))
        return evaluate_claim(design.spec, data).verdict != "pass"

    return trial


_TEXT = {
    "crossed": "812 crossed pairs of 29 bodies, Spearman under the crossed bootstrap",
    "crossed12": "132 crossed pairs of 12 bodies, Spearman under the crossed bootstrap",
    "cluster": "30 clusters of 10 units, Spearman under the cluster bootstrap",
    **{
        _contrast_name(pairs): f"{pairs} iid paired differences, contrast (t interval, "
        "sign-flip test and skewness guard)"
        for pairs in CONTRAST_PAIRS
    },
}
SCENARIOS: list[Scenario] = [
    Scenario(
        name=f"power.{name}.{rule}",
        description=f"{_TEXT[name]}: an effect equal to the "
        + ("gate's reported mde" if rule == "after" else "old iid Fisher-z / t-formula mde")
        + " is planted; counted: the claim does not pass (a miss; 0.2 at 80% power)",
        trial=_trial(name, rule),
        nominal=1.0 - POWER,
        bound=MISS_BOUND,
        fast_datasets=300,
    )
    for name in DESIGNS
    for rule in ("before", "after")
]
