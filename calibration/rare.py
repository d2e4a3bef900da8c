"""Calibration of associations with a rare binary outcome (issue 25 #2; DESIGN §5).

Settings (each scenario named ``rare.<setting>.<rule>``): n iid units, x
standard normal, y binary and independent of x; the claim is an association of
x and y, Pearson, ``direction: nonzero``, 400 draws. Counted: a pass (two-sided
false pass, nominal 0.05).

- ``events_<k>``: n = 40 with exactly k events (y = 1) at random units.
- ``bernoulli``: n = 40, y ~ Bernoulli(0.05) (0 to about 6 events; a dataset
  without an event is refused or inconclusive, which is no pass).
- ``grid``: each dataset draws k uniformly from 1..10 and n from (20, 40, 100,
  200), the issue's whole range in one rate.

``before``: the old rule, the percentile interval of the iid bootstrap with its
undefined (eventless) draws left out, refused only above half of them (the stats
core, as the old evaluator called it); ``after``: the gate (the permutation test
conditional on the event count decides with the interval, and too few events for
any p below the level are inconclusive).
"""

from __future__ import annotations

import numpy as np

from gate_service.claims import ClaimData, evaluate_claim
from gate_service.stats import BootstrapOptions, bootstrap_correlation, make_scheme
from schemas import ExperimentSpec

from . import Scenario, Trial
from .data import claim_data, claim_spec

N_BOOT = 400
UNITS = ExperimentSpec.model_validate(
    {
        "name": "calibration.rare.v1",
        "unit_keys": ["unit"],
        "measures": {"y": {"type": "real"}},
        "covariates": {"x": "real"},
    }
)


def exact_events(rng: np.random.Generator, n: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """(x, y), each (n,): y has exactly k ones at random units."""
    y = np.zeros(n)
    y[rng.choice(n, k, replace=False)] = 1.0
    return rng.normal(size=n), y


def _data(x: np.ndarray, y: np.ndarray) -> ClaimData:
    rows = [
        ({"unit": f"u{i:03d}"}, None, {"y": float(yi)}, {"x": float(xi)})
        for i, (xi, yi) in enumerate(zip(x, y, strict=True))
    ]
    return claim_data(UNITS, rows)


def gate_passes(x: np.ndarray, y: np.ndarray, seed: int) -> bool:
    if float(y.min()) == float(y.max()):
        return False  # no event: the gate says the outcome is constant (inconclusive)
    spec = claim_spec(
        kind="association",
        experiment=UNITS.name,
        outcome="y",
        x={"covariate": "x"},
        metric="pearson",
        direction="nonzero",
        n_boot=N_BOOT,
        seed=seed,
    )
    return evaluate_claim(spec, _data(x, y)).verdict == "pass"


def old_passes(x: np.ndarray, y: np.ndarray, seed: int) -> bool:
    if float(y.min()) == float(y.max()):
        return False
    options = BootstrapOptions(rng=np.random.default_rng(seed), n_boot=N_BOOT)
    result = bootstrap_correlation(
        x, y, make_scheme("iid", n=x.size), kind="pearson", options=options
    )
    if result.n_degenerate > 0.5 * N_BOOT:
        return False
    low, high = result.ci
    return bool(low > 0.0 or high < 0.0)


def _trial(draw: object, rule: str) -> Trial:
    decide = gate_passes if rule == "after" else old_passes

    def trial(rng: np.random.Generator) -> bool:
        x, y = draw(rng)  # type: ignore[operator]
        return decide(x, y, int(rng.integers(2**31)))

    return trial


def _grid(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    n = int(rng.choice([20, 40, 100, 200]))
    return exact_events(rng, n, int(rng.integers(1, 11)))


def _bernoulli(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    return rng.normal(size=40), (rng.random(40) < 0.05).astype(np.float64)


def _scenarios() -> list[Scenario]:
    out: list[Scenario] = []
    for k in (1, 2, 3, 5):

        def draw(rng: np.random.Generator, k: int = k) -> tuple[np.ndarray, np.ndarray]:
            return exact_events(rng, 40, k)

        for rule, datasets in (("before", 150), ("after", 300)):
            out.append(
                Scenario(
                    f"rare.events_{k}.{rule}",
                    f"40 iid units, exactly {k} events, null association, nonzero: "
                    f"two-sided false pass; {rule}",
                    _trial(draw, rule),
                    nominal=0.05,
                    bound=0.08,
                    fast_datasets=datasets,
                )
            )
    settings: tuple[tuple[str, object, str], ...] = (
        ("bernoulli", _bernoulli, "40 iid units, y ~ Bernoulli(0.05)"),
        ("grid", _grid, "1-10 events (uniform) at n in (20, 40, 100, 200)"),
    )
    for name, sampler, text in settings:
        for rule, datasets in (("before", 200), ("after", 500)):
            out.append(
                Scenario(
                    f"rare.{name}.{rule}",
                    f"{text}, null association, nonzero: two-sided false pass; {rule}",
                    _trial(sampler, rule),
                    nominal=0.05,
                    bound=0.075,
                    fast_datasets=datasets,
                )
            )
    return out


SCENARIOS = _scenarios()
