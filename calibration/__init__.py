"""Calibration of the gate's decisions on simulated data (DESIGN §5; STYLE 15).

A rule can be computed correctly and still decide wrongly, so every decision rule
of the claim evaluators has scenarios here: a generative model with a known truth
(a null, or a planted effect) and the event that counts (a false pass, a miss, an
interval that fails to cover). Running a scenario on many independent datasets
gives a rate with its exact (Clopper–Pearson) binomial 95% interval.

- `Scenario`: a named trial ``rng -> bool`` (True = the counted event happened)
  with the rate the rule promises (`nominal`) and the bound a test asserts
  (`bound`: the observed rate must not exceed it).
- `run(scenario, datasets, seed)` -> `Rate`.
- `SCENARIOS`: every registered scenario, by module (one module per rule).

`benchmarks/calibration.py` prints all of them (the study, with before/after rows in
`docs/calibration.md`); `tests/calibration/` runs a fast subset with their bounds.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.stats import binomtest

Trial = Callable[[np.random.Generator], bool]


@dataclass(frozen=True)
class Scenario:
    """One calibration setting.

    Attributes:
        name: short identifier, e.g. ``"beats_baseline.tied_baseline"``.
        description: what is simulated and which event is counted.
        trial: simulates one dataset from the generator, scores it the way the gate
            does, and returns True when the counted event happened.
        nominal: the rate the rule promises (e.g. 0.025 for a one-sided false pass).
        bound: the largest observed rate a test accepts.
        fast_datasets: datasets a test runs (tens of seconds in all).
    """

    name: str
    description: str
    trial: Trial
    nominal: float
    bound: float
    fast_datasets: int = 300


@dataclass(frozen=True)
class Rate:
    """An observed rate with its exact binomial 95% interval."""

    scenario: str
    hits: int
    datasets: int
    low: float
    high: float
    seconds: float

    @property
    def rate(self) -> float:
        return self.hits / self.datasets

    def line(self) -> str:
        return (
            f"{self.scenario}: {self.hits}/{self.datasets} = {self.rate:.3f} "
            f"[{self.low:.3f}, {self.high:.3f}] ({self.seconds:.1f} s)"
        )


def clopper_pearson(hits: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact binomial interval for hits out of n."""
    ci = binomtest(hits, n).proportion_ci(confidence_level=level, method="exact")
    return float(ci.low), float(ci.high)


def run(scenario: Scenario, datasets: int, seed: int = 0) -> Rate:
    """Run `datasets` independent trials from one seeded generator."""
    from gate_service.claims import decisions_only

    rng = np.random.default_rng([seed, datasets])
    started = time.perf_counter()
    with decisions_only():  # the verdicts count here, not their units-needed extras
        hits = sum(bool(scenario.trial(rng)) for _ in range(datasets))
    low, high = clopper_pearson(hits, datasets)
    return Rate(scenario.name, hits, datasets, low, high, time.perf_counter() - started)


def fast(name: str) -> tuple[Rate, Scenario]:
    """The scenario called ``name`` (``module.setting.rule``) run at its fast size (the
    tests'), from seed 0, its line printed with its bound; the rate and the scenario."""
    from importlib import import_module

    module = import_module(f"{__name__}.{name.split('.')[0]}")
    scenario = next(s for s in module.SCENARIOS if s.name == name)
    rate = run(scenario, scenario.fast_datasets)
    print(rate.line(), f"(bound {scenario.bound:g}, nominal {scenario.nominal:g})")
    return rate, scenario


def scenarios() -> list[Scenario]:
    """Every registered scenario (modules imported lazily: they import the evaluators)."""
    from importlib import import_module

    out: list[Scenario] = []
    for module in MODULES:
        out.extend(import_module(f"{__name__}.{module}").SCENARIOS)
    return out


#: One module per decision rule; each defines ``SCENARIOS: list[Scenario]``.
MODULES: list[str] = [
    "families",
    "power",
    "beats_baseline",
    "clusters",
    "contrasts",
    "sequential",
    "schemes",
    "rare",
    "skew",
]
