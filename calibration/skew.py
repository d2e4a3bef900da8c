"""Calibration of a mean contrast on skewed differences (issue 25 #4; DESIGN §5).

Settings (``skew.lognormal_<n>.<rule>``): n iid paired differences
d = exp(z) - exp(1/2), z standard normal (lognormal(0, 1) centred at its mean,
so the mean difference is 0; skewness 6.2). The claim: a contrast of the two
measures, ``direction: less`` (the side a right skew over-passes: a sample that
misses the long right tail has a low mean and a low sd), 500 draws. Counted: a
pass (one-sided false pass, nominal 0.025).

``before``: the old rule, the t interval wholly below 0 and the sign-flip p <
alpha (the stats core, as the old evaluator decided); ``after``: the gate (the
same, and inconclusive where the sample skewness exceeds
`contrast.skew_limit(n)`).

``skew.median_<n>.<direction>``: the same lognormal centred at its median (0),
``estimand: median``, directions less and greater: the sign test is exact under any
shape, so the false pass is at most 0.025 (it is conservative: discrete).
"""

from __future__ import annotations

import numpy as np

from gate_service.claims import evaluate_claim
from gate_service.stats import mean_t_interval, sign_flip_test

from . import Scenario, Trial
from .contrasts import PAIRED, paired_data
from .data import claim_spec

N_BOOT = 500


def lognormal(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.exp(rng.normal(size=n)) - np.exp(0.5)


def before(n: int) -> Trial:
    def trial(rng: np.random.Generator) -> bool:
        d = lognormal(rng, n)
        high = mean_t_interval(d, level=0.95).high
        flip = sign_flip_test(d, rng=np.random.default_rng(int(rng.integers(2**32))))
        return bool(high < 0.0 and flip.p < 0.05)

    return trial


def after(n: int) -> Trial:
    def trial(rng: np.random.Generator) -> bool:
        d = lognormal(rng, n)
        spec = claim_spec(
            kind="contrast",
            experiment=PAIRED.name,
            measures=["a", "b"],
            direction="less",
            n_boot=N_BOOT,
            seed=int(rng.integers(2**31)),
        )
        return evaluate_claim(spec, paired_data(d)).verdict == "pass"

    return trial


def median(n: int, direction: str) -> Trial:
    """``estimand: median`` on lognormal(0, 1) differences centred at their median (0)."""

    def trial(rng: np.random.Generator) -> bool:
        d = np.exp(rng.normal(size=n)) - 1.0
        spec = claim_spec(
            kind="contrast",
            experiment=PAIRED.name,
            measures=["a", "b"],
            direction=direction,
            estimand="median",
        )
        return evaluate_claim(spec, paired_data(d)).verdict == "pass"

    return trial


SCENARIOS: list[Scenario] = [
    *(
        Scenario(
            f"skew.lognormal_{n}.{rule}",
            f"{n} lognormal(0, 1) differences centred at their mean, direction less: "
            f"one-sided false pass; {rule}",
            make(n),
            nominal=0.025,
            bound=0.045,
            fast_datasets=datasets,
        )
        for n in (10, 20, 40)
        for rule, make, datasets in (("before", before, 200), ("after", after, 500))
    ),
    *(
        Scenario(
            f"skew.median_{n}.{direction}",
            f"{n} lognormal(0, 1) differences centred at their median, estimand median, "
            f"direction {direction}: one-sided false pass of the exact sign test",
            median(n, direction),
            nominal=0.025,
            bound=0.035,
            fast_datasets=600,
        )
        for n in (10, 40)
        for direction in ("less", "greater")
    ),
]
