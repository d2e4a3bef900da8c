"""Calibration of the paired contrast (DESIGN §5-6): the sign-flip test at every n, small-n intervals.

Settings (each scenario named ``contrasts.<setting>.<rule>``):

- ``null_n21``, ``null_n25``: n = 21 (25) paired differences, iid normal with
  mean 0. The claim: ``direction: nonzero``. Counted: a pass (two-sided false
  pass, nominal 0.05). ``before``: the old rule above n = 20, the percentile
  bootstrap interval alone (the Monte Carlo sign-flip test was only
  reported); ``after``: the gate (the t interval below 60 pairs, and the
  sign-flip p < alpha at every n).
- ``coverage_n5``, ``coverage_n10``: n = 5 (10) differences, normal with mean
  0.05 and sd 0.03 (the same-body contrast's scale). Counted: the reported
  95% interval misses 0.05 (nominal 0.05). ``before``: the percentile
  bootstrap interval (the old one at every n); ``after``: the gate's interval
  (the t interval with n - 1 df).
- ``coverage_n30``, ``_n50``, ``_n70``, ``_n100``: the same at larger n,
  ``before`` (percentile) and ``after`` (the gate: t below 60 pairs,
  percentile from 60): where the small-n threshold
  (`resampling.T_INTERVAL_BELOW` = 60) comes from; study rows, not tested.
"""

from __future__ import annotations

import numpy as np

from gate_service.claims import ClaimData, evaluate_claim
from gate_service.stats import BootstrapOptions, bootstrap_mean, make_scheme
from schemas import ExperimentSpec

from . import Scenario, Trial
from .data import Row, claim_data, claim_spec

N_BOOT = 500
PLANTED_MEAN, PLANTED_SD = 0.05, 0.03

PAIRED = ExperimentSpec.model_validate(
    {
        "name": "calibration.paired.v1",
        "unit_keys": ["seed"],
        "measures": {"a": {"type": "real"}, "b": {"type": "real"}},
    }
)


def paired_data(d: np.ndarray) -> ClaimData:
    """``PAIRED``'s claim data for differences ``d (n,)``: unit ``i`` has ``a = d[i]``,
    ``b = 0``."""
    rows: list[Row] = [
        ({"seed": f"{i:03d}"}, None, {"a": float(di), "b": 0.0}, {}) for i, di in enumerate(d)
    ]
    return claim_data(PAIRED, rows)


def _percentile(rng: np.random.Generator, d: np.ndarray) -> tuple[float, float]:
    options = BootstrapOptions(rng=np.random.default_rng(int(rng.integers(2**32))), n_boot=N_BOOT)
    low, high = bootstrap_mean(d, make_scheme("iid", n=d.shape[0]), options=options).ci
    return low, high


def _gate_ci(rng: np.random.Generator, d: np.ndarray) -> tuple[str, tuple[float, float] | None]:
    spec = claim_spec(
        kind="contrast",
        experiment=PAIRED.name,
        measures=["a", "b"],
        direction="nonzero",
        n_boot=N_BOOT,
        seed=int(rng.integers(2**31)),
    )
    evaluation = evaluate_claim(spec, paired_data(d))
    return evaluation.verdict, evaluation.ci


def null_before(n: int) -> Trial:
    def trial(rng: np.random.Generator) -> bool:
        low, high = _percentile(rng, rng.normal(0.0, 1.0, n))
        return bool(low > 0.0 or high < 0.0)

    return trial


def null_after(n: int) -> Trial:
    def trial(rng: np.random.Generator) -> bool:
        return _gate_ci(rng, rng.normal(0.0, 1.0, n))[0] == "pass"

    return trial


def coverage_before(n: int) -> Trial:
    def trial(rng: np.random.Generator) -> bool:
        low, high = _percentile(rng, rng.normal(PLANTED_MEAN, PLANTED_SD, n))
        return not low <= PLANTED_MEAN <= high

    return trial


def coverage_after(n: int) -> Trial:
    def trial(rng: np.random.Generator) -> bool:
        ci = _gate_ci(rng, rng.normal(PLANTED_MEAN, PLANTED_SD, n))[1]
        return ci is None or not ci[0] <= PLANTED_MEAN <= ci[1]

    return trial


_RULES = {
    "null": (
        "percentile bootstrap alone (old rule above n = 20)",
        "the gate (t interval and the Monte Carlo sign-flip test)",
    ),
    "coverage": ("percentile bootstrap interval (old)", "the gate's interval"),
}


def _pair(setting: str, n: int, datasets: int) -> list[Scenario]:
    if setting == "null":
        what = f"{n} null normal paired differences, nonzero: two-sided false pass"
        trials = (null_before(n), null_after(n))
        bound = 0.065
    else:
        what = (
            f"{n} paired differences N({PLANTED_MEAN}, {PLANTED_SD}^2): the 95% interval "
            f"misses {PLANTED_MEAN}"
        )
        trials = (coverage_before(n), coverage_after(n))
        bound = 0.075
    return [
        Scenario(
            f"contrasts.{setting}_n{n}.{rule}",
            f"{what}; {how}",
            trial,
            nominal=0.05,
            bound=bound,
            fast_datasets=datasets,
        )
        for rule, how, trial in zip(("before", "after"), _RULES[setting], trials, strict=True)
    ]


SCENARIOS: list[Scenario] = [
    *_pair("null", 21, 2000),
    *_pair("null", 25, 2000),
    *_pair("coverage", 5, 1000),
    *_pair("coverage", 10, 1000),
    *_pair("coverage", 30, 1000),
    *_pair("coverage", 50, 1000),
    *_pair("coverage", 70, 1000),
    *_pair("coverage", 100, 1000),
]
