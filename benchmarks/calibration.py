"""Calibration of the gate's rules on simulated data (a study, not a test).

    python benchmarks/calibration.py [--datasets 500] [--n-boot 1000] [--seed 0]
    python benchmarks/calibration.py --scenarios [--datasets N] [--only PREFIX]

The second form runs every scenario registered in `calibration` (one
module per decision rule, each with a "before" row — the old rule, reimplemented —
and an "after" row — the gate's evaluator), with each scenario's own test size
unless --datasets is given; the tests in tests/calibration/ assert the same bounds.

For each setting, ``--datasets`` independent datasets are simulated and scored the way
the gate scores a claim; printed is the rate at which a 95% interval excludes the
null (false passes under a null; misses under a planted effect), with its exact
(Clopper–Pearson) binomial 95% CI.

(a) crossed pairwise null: 29 bodies, all 812 ordered pairs; x = source + target
    effects + noise (like morphology distance), y = independent source + target
    effects + pair noise. Association Spearman(x, y) with an iid bootstrap over pairs
    vs the crossed (pigeonhole) bootstrap over sources and targets.
(b) pseudo-replicated seeds: 40 units x 3 seeds, y = unit effect + small seed noise,
    x a unit-level covariate, no association. Seeds counted as units (n = 120) vs
    seeds collapsed to units first (n = 40), iid bootstrap.
(c) coverage under a planted effect: a paired contrast (n = 10, mean difference 0.05,
    sd 0.03) and a correlation (n = 50 bivariate normal units, rho = 0.4, population
    Spearman 6/pi·asin(rho/2)), percentile and BCa intervals.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable

import numpy as np
from scipy.stats import binomtest

from gate_service.stats import (
    BootstrapOptions,
    bootstrap_correlation,
    bootstrap_mean,
    make_scheme,
)


def crossed_null(rng: np.random.Generator, bodies: int = 29) -> tuple[np.ndarray, ...]:
    source, target = np.array(
        [(s, t) for s in range(bodies) for t in range(bodies) if s != t]
    ).T
    u, v = rng.normal(0, 1, bodies), rng.normal(0, 1, bodies)
    a, b = rng.normal(0, 1, bodies), rng.normal(0, 1, bodies)
    x = u[source] + v[target] + rng.normal(0, 0.5, source.size)
    y = a[source] + b[target] + rng.normal(0, 1, source.size)
    return x, y, source, target


def seeds_null(rng: np.random.Generator, units: int = 40, seeds: int = 3) -> tuple[np.ndarray, ...]:
    x = rng.normal(0, 1, units)
    effect = rng.normal(0, 1, units)
    y = effect[:, None] + rng.normal(0, 0.1, (units, seeds))
    return np.repeat(x, seeds), y.ravel(), x, y.mean(axis=1)


def excludes(ci: tuple[float, float], value: float) -> bool:
    return not ci[0] <= value <= ci[1]


def rate(hits: int, n: int) -> str:
    ci = binomtest(hits, n).proportion_ci(method="exact")
    return f"{hits / n:6.3f}  [{ci.low:.3f}, {ci.high:.3f}]"


def study(name: str, n: int, trial: Callable[[np.random.Generator], bool], seed: int) -> str:
    rng = np.random.default_rng(seed)
    started = time.perf_counter()
    hits = sum(trial(rng) for _ in range(n))
    return f"| {name} | {n} | {rate(hits, n)} | {time.perf_counter() - started:.0f} s |"


def run_scenarios(datasets: int | None, seed: int, only: str) -> None:
    """Every registered scenario: rate, exact 95% CI, nominal rate and the tested bound."""
    from calibration import run, scenarios

    print(f"scenarios of calibration; seed {seed}")
    print("| scenario | datasets | rate [exact 95% CI] | nominal | bound | within bound | time |")
    print("|---|---|---|---|---|---|---|")
    for scenario in scenarios():
        if not scenario.name.startswith(only):
            continue
        rate = run(scenario, datasets or scenario.fast_datasets, seed)
        within = "yes" if rate.rate <= scenario.bound else "no"
        print(
            f"| {scenario.name} | {rate.datasets} | {rate.rate:.3f} [{rate.low:.3f}, "
            f"{rate.high:.3f}] | {scenario.nominal:g} | {scenario.bound:g} | {within} | "
            f"{rate.seconds:.0f} s |",
            flush=True,
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--datasets", type=int, default=None)
    parser.add_argument("--n-boot", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--scenarios", action="store_true", help="run the registered decision-rule scenarios"
    )
    parser.add_argument("--only", default="", help="with --scenarios: a name prefix")
    args = parser.parse_args()
    if args.scenarios:
        run_scenarios(args.datasets, args.seed, args.only)
        return
    b, n = args.n_boot, args.datasets or 500

    def crossed(kind: str) -> Callable[[np.random.Generator], bool]:
        def trial(rng: np.random.Generator) -> bool:
            x, y, source, target = crossed_null(rng)
            scheme = (
                make_scheme("iid", n=x.size) if kind == "iid"
                else make_scheme("crossed", [source, target])
            )
            result = bootstrap_correlation(x, y, scheme, options=BootstrapOptions(rng=rng, n_boot=b))
            return excludes(result.ci, 0.0)
        return trial

    def seeds(collapsed: bool) -> Callable[[np.random.Generator], bool]:
        def trial(rng: np.random.Generator) -> bool:
            x_rows, y_rows, x_units, y_units = seeds_null(rng)
            x, y = (x_units, y_units) if collapsed else (x_rows, y_rows)
            result = bootstrap_correlation(
                x, y, make_scheme("iid", n=x.size), options=BootstrapOptions(rng=rng, n_boot=b)
            )
            return excludes(result.ci, 0.0)
        return trial

    def contrast_miss(method: str) -> Callable[[np.random.Generator], bool]:
        def trial(rng: np.random.Generator) -> bool:
            d = rng.normal(0.05, 0.03, 10)
            options = BootstrapOptions(rng=rng, n_boot=b, method=method)
            result = bootstrap_mean(d, make_scheme("iid", n=10), options=options)
            return excludes(result.ci, 0.05)
        return trial

    rho = 0.4
    spearman_true = 6 / math.pi * math.asin(rho / 2)

    def correlation_miss(method: str) -> Callable[[np.random.Generator], bool]:
        def trial(rng: np.random.Generator) -> bool:
            z = rng.multivariate_normal([0, 0], [[1, rho], [rho, 1]], size=50)
            result = bootstrap_correlation(
                z[:, 0],
                z[:, 1],
                make_scheme("iid", n=50),
                options=BootstrapOptions(rng=rng, n_boot=b, method=method),
            )
            return excludes(result.ci, spearman_true)
        return trial

    print(f"datasets per setting: {n}; bootstrap draws per interval: {b}; seed {args.seed}")
    print("| setting | datasets | rate the 95% CI excludes the truth [95% CI] | time |")
    print("|---|---|---|---|")
    rows = [
        ("(a) crossed null, iid bootstrap over 812 pairs: false passes", crossed("iid")),
        ("(a) crossed null, crossed bootstrap (source x target): false passes", crossed("crossed")),
        ("(b) seeds counted as units (n = 120): false passes", seeds(False)),
        ("(b) seeds collapsed to units (n = 40): false passes", seeds(True)),
        ("(c) paired contrast n = 10, percentile: misses (1 - coverage)", contrast_miss("percentile")),
        ("(c) paired contrast n = 10, BCa: misses", contrast_miss("bca")),
        ("(c) Spearman n = 50, percentile: misses", correlation_miss("percentile")),
        ("(c) Spearman n = 50, BCa: misses", correlation_miss("bca")),
    ]
    for index, (name, trial) in enumerate(rows):
        print(study(name, n, trial, args.seed + index), flush=True)


if __name__ == "__main__":
    main()
