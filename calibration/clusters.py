"""Calibration of cluster intervals (DESIGN §5): few clusters, and one-way clusters on crossings.

Settings (each scenario named ``clusters.<setting>.<rule>``):

- ``crossed_by_target``: 29 bodies, all 812 ordered (source, target) pairs;
  x = source + target effects + noise (like morphology distance), y =
  independent source + target effects + pair noise (x: sd 1, 1, 0.5; y: sd
  1, 1, 1), so there is no association. The claim: an association with
  ``direction: negative`` and ``bootstrap: {scheme: cluster, keys:
  [target]}``, as the paper claims file clusters its 812 pairs. Counted: a
  pass (one-sided false pass, nominal 0.025). ``before``: the percentile
  cluster bootstrap (the old rule); ``cluster_t``: the cluster t interval
  alone, which shows that no one-way interval holds the level on a
  crossing; ``after``: the gate (the wider of the cluster t and the crossed
  interval). ``crossed_by_target_12``: the same on 12 bodies (132 pairs), the
  fast test's variant.
- ``seven_clusters``: 7 sites x 6 members (members nested in sites); a paired
  difference a - b = site effect + member noise (sd sqrt(0.5) each) with
  mean 0. The claim: a contrast of the two measures, ``direction:
  nonzero``, clustered by site. Counted: a pass (two-sided false pass,
  nominal 0.05). ``before``: the percentile cluster bootstrap (n = 42 > 20,
  so the old rule had no sign-flip condition); ``after``: the gate.
- ``five_clusters``: the same with 5 sites, the gate's minimum
  (`resampling.MIN_CLUSTERS`); ``after`` only: with the cluster t the
  minimum need not rise.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import stats

from gate_service.claims import ClaimData, evaluate_claim
from gate_service.stats import (
    BootstrapOptions,
    bootstrap_correlation,
    bootstrap_mean,
    make_scheme,
)
from schemas import ExperimentSpec

from . import Scenario, Trial
from .data import Row, claim_data, claim_spec

N_BOOT = 500
BODIES = 29
#: the crossed design of the fast test (29 bodies take about a minute per 300 datasets)
SMALL_BODIES = 12
MEMBERS = 6

PAIRS = ExperimentSpec.model_validate(
    {
        "name": "calibration.crossed_pairs.v1",
        "unit_keys": ["source", "target"],
        "measures": {"y": {"type": "real"}},
        "covariates": {"x": "real"},
    }
)
SITES = ExperimentSpec.model_validate(
    {
        "name": "calibration.sites.v1",
        "unit_keys": ["site", "member"],
        "measures": {"a": {"type": "real"}, "b": {"type": "real"}},
    }
)


def crossed_pairs(rng: np.random.Generator, bodies: int = BODIES) -> tuple[np.ndarray, ...]:
    """(source, target, x, y), each (bodies (bodies - 1),): the null design of ``crossed_*``."""
    source, target = np.array([(s, t) for s in range(bodies) for t in range(bodies) if s != t]).T
    u, v = rng.normal(0.0, 1.0, bodies), rng.normal(0.0, 1.0, bodies)
    a, b = rng.normal(0.0, 1.0, bodies), rng.normal(0.0, 1.0, bodies)
    x = u[source] + v[target] + rng.normal(0.0, 0.5, source.size)
    y = a[source] + b[target] + rng.normal(0.0, 1.0, source.size)
    return source, target, x, y


def pairs_data(source: np.ndarray, target: np.ndarray, x: np.ndarray, y: np.ndarray) -> ClaimData:
    rows: list[Row] = [
        ({"source": f"s{s:02d}", "target": f"t{t:02d}"}, None, {"y": float(yi)}, {"x": float(xi)})
        for s, t, xi, yi in zip(source.tolist(), target.tolist(), x, y, strict=True)
    ]
    return claim_data(PAIRS, rows)


def _association(**fields: Any) -> Any:
    return claim_spec(
        kind="association",
        experiment=PAIRS.name,
        outcome="y",
        x={"covariate": "x"},
        metric="spearman",
        direction="negative",
        bootstrap={"scheme": "cluster", "keys": ["target"]},
        # the design's scheme is crossed: the stated one-way scheme is run on purpose
        scheme_exception="calibration of the one-way cluster scheme on a crossing",
        n_boot=N_BOOT,
        **fields,
    )


def _cluster_bootstrap(rng: np.random.Generator, x: np.ndarray, y: np.ndarray, target: np.ndarray):
    scheme = make_scheme("cluster", [target])
    options = BootstrapOptions(rng=np.random.default_rng(int(rng.integers(2**32))), n_boot=N_BOOT)
    return bootstrap_correlation(x, y, scheme, kind="spearman", options=options)


def crossed_before(bodies: int) -> Trial:
    def trial(rng: np.random.Generator) -> bool:
        source, target, x, y = crossed_pairs(rng, bodies)
        return bool(_cluster_bootstrap(rng, x, y, target).ci[1] < 0.0)

    return trial


def crossed_cluster_t(bodies: int) -> Trial:
    def trial(rng: np.random.Generator) -> bool:
        source, target, x, y = crossed_pairs(rng, bodies)
        result = _cluster_bootstrap(rng, x, y, target)
        se = result.standard_error * np.sqrt(bodies / (bodies - 1))
        return bool(result.estimate + stats.t.ppf(0.975, bodies - 1) * se < 0.0)

    return trial


def crossed_after(bodies: int) -> Trial:
    def trial(rng: np.random.Generator) -> bool:
        source, target, x, y = crossed_pairs(rng, bodies)
        spec = _association(seed=int(rng.integers(2**31)))
        return evaluate_claim(spec, pairs_data(source, target, x, y)).verdict == "pass"

    return trial


def sites(rng: np.random.Generator, n_sites: int) -> tuple[np.ndarray, np.ndarray]:
    """(site, d), each (n_sites * MEMBERS,): site share 0.5 of the null differences' variance."""
    site = np.repeat(np.arange(n_sites), MEMBERS)
    d = np.sqrt(0.5) * rng.normal(size=n_sites)[site] + np.sqrt(0.5) * rng.normal(size=site.size)
    return site, d


def _sites_data(site: np.ndarray, d: np.ndarray) -> ClaimData:
    rows: list[Row] = [
        ({"site": f"s{s}", "member": f"s{s}m{i}"}, None, {"a": float(di), "b": 0.0}, {})
        for i, (s, di) in enumerate(zip(site.tolist(), d, strict=True))
    ]
    return claim_data(SITES, rows)


def sites_before(n_sites: int) -> Trial:
    def trial(rng: np.random.Generator) -> bool:
        site, d = sites(rng, n_sites)
        options = BootstrapOptions(
            rng=np.random.default_rng(int(rng.integers(2**32))), n_boot=N_BOOT
        )
        low, high = bootstrap_mean(d, make_scheme("cluster", [site]), options=options).ci
        return bool(low > 0.0 or high < 0.0)

    return trial


def sites_after(n_sites: int) -> Trial:
    def trial(rng: np.random.Generator) -> bool:
        site, d = sites(rng, n_sites)
        spec = claim_spec(
            kind="contrast",
            experiment=SITES.name,
            measures=["a", "b"],
            direction="nonzero",
            bootstrap={"scheme": "cluster", "keys": ["site"]},
            n_boot=N_BOOT,
            seed=int(rng.integers(2**31)),
        )
        return evaluate_claim(spec, _sites_data(site, d)).verdict == "pass"

    return trial


def _crossed(bodies: int, datasets: int) -> list[Scenario]:
    setting = "crossed_by_target" if bodies == BODIES else f"crossed_by_target_{bodies}"
    pairs = bodies * (bodies - 1)
    what = (
        f"{pairs} null crossed pairs ({bodies} bodies), association clustered by target, "
        "direction negative: one-sided false pass"
    )
    rules = (
        ("before", "percentile cluster bootstrap (old rule)", crossed_before),
        ("cluster_t", f"cluster t interval alone ({bodies - 1} df)", crossed_cluster_t),
        ("after", "the gate: wider of the cluster t and the crossed interval", crossed_after),
    )
    return [
        Scenario(
            f"clusters.{setting}.{rule}",
            f"{what}; {how}",
            trial(bodies),
            nominal=0.025,
            bound=0.05,
            fast_datasets=datasets,
        )
        for rule, how, trial in rules
    ]


def _sites(n_sites: int, rule: str, how: str, trial: Trial) -> Scenario:
    setting = {7: "seven_clusters", 5: "five_clusters"}[n_sites]
    return Scenario(
        f"clusters.{setting}.{rule}",
        f"{n_sites} sites x {MEMBERS} members, null paired contrast clustered by site, "
        f"nonzero: two-sided false pass; {how}",
        trial,
        nominal=0.05,
        bound=0.075,
        fast_datasets=1000,
    )


SCENARIOS: list[Scenario] = [
    *_crossed(BODIES, 300),
    *_crossed(SMALL_BODIES, 600),
    _sites(7, "before", "percentile cluster bootstrap (old rule)", sites_before(7)),
    _sites(7, "after", "the gate (cluster t, 6 df, and the sign-flip test)", sites_after(7)),
    _sites(5, "after", "the gate (cluster t, 4 df, and the sign-flip test)", sites_after(5)),
]
