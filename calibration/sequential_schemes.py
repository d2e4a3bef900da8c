"""Calibration of looks for cluster and crossed associations (issue 27).

The iid association's pass needs its permutation p below the look's level
(`gate_service.claims.association`); a cluster or crossed association is decided by its
interval alone (the cluster t interval; on a crossed design the wider of it and the
crossed bootstrap's). These scenarios measure what that does at the small levels of
the open-ended default, on nulls with the dependence the schemes are for:

- ``cluster``: clusters (targets) of 4 members; x = u_t + e, y = a_t + e' (cluster
  effects and noise standard normal, all independent), so x and y are independent but
  each is correlated within a cluster. ``bootstrap: {scheme: cluster, keys:
  [target]}``. A look adds 2 new clusters (8 units), 10 looks (20 clusters, 80 units);
  the looks before 5 clusters are inconclusive.
- ``crossed``: all 132 ordered pairs of 12 bodies in a random order, 10 looks of a
  tenth each; x = u_s + v_t + e (sd 1, 1, 0.5), y = a_s + b_t + e' (sd 1, 1, 1),
  independent (`calibration.clusters.crossed_pairs`). ``bootstrap: {scheme: crossed,
  keys: [source, target]}``.
- ``shared``: all 132 ordered pairs of 12 bodies in a random order, 10 looks of a
  tenth each, one effect per body in both of its roles: x = u_s + u_t + e, y = a_s +
  a_t + e' (all standard normal, independent; `calibration.schemes.dyadic`), so x and
  y are independent but pairs sharing a body are correlated through it in either
  role. ``bootstrap: {scheme: shared, keys: [source, target]}`` (the design's own).

Direction ``negative`` (as the distance law), alpha 0.05, one-sided nominal 0.025.
``.open_ended``: 10 looks under the default, counted a pass at any look.
``.small_level``: one test at the open-ended look-2 level (two-sided 0.0076) on the
fifth look's data (10 clusters, 40 units; 66 pairs), counted a pass (nominal 0.0038).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from gate_service.claims import ClaimData, evaluate_claim
from schemas import ClaimSpec, ExperimentSpec

from . import Scenario
from .clusters import PAIRS, crossed_pairs, pairs_data
from .data import Row, claim_data, claim_spec
from .schemes import PAIRS as BODY_PAIRS
from .schemes import body_pairs_data, dyadic
from .sequential import ALPHA, BOUND_200, LOOKS, N_BOOT, run_looks
from .sequential_kinds import SMALL_ALPHA, SMALL_BOUND, SMALL_DATASETS, Looks

MEMBERS, CLUSTERS_PER_LOOK = 4, 2
BODIES = 12
SMALL_LOOK = 4  # the fifth look: 10 clusters, or 66 of the 132 pairs

CLUSTERED = ExperimentSpec.model_validate(
    {
        "name": "calibration.looks.clustered",
        "description": "members nested in targets",
        "unit_keys": ["target", "member"],
        "measures": {"y": {"type": "real"}},
        "covariates": {"x": "real"},
    }
)
SCHEMES: dict[str, dict[str, Any]] = {
    "cluster": {"scheme": "cluster", "keys": ["target"]},
    "crossed": {"scheme": "crossed", "keys": ["source", "target"]},
    "shared": {"scheme": "shared", "keys": ["source", "target"]},
}
EXPERIMENTS = {"cluster": CLUSTERED.name, "crossed": PAIRS.name, "shared": BODY_PAIRS.name}


def association_spec(scheme: str, **fields: Any) -> ClaimSpec:
    fields = {"alpha": ALPHA, **fields}
    return claim_spec(
        name=f"looks-{scheme}",
        kind="association",
        experiment=EXPERIMENTS[scheme],
        outcome="y",
        x={"covariate": "x"},
        direction="negative",
        n_boot=N_BOOT,
        bootstrap=SCHEMES[scheme],
        scheme_exception="calibration of the stated scheme on its own null",
        **fields,
    )


def cluster_looks(rng: np.random.Generator, upto: int) -> list[ClaimData]:
    """The first `upto` of the 10 growing datasets of one clustered trial (2 new
    clusters a look; the draws are those of all 10)."""
    clusters = LOOKS * CLUSTERS_PER_LOOK
    u, a = rng.standard_normal(clusters), rng.standard_normal(clusters)
    rows: list[Row] = []
    for c in range(clusters):
        e, f = rng.standard_normal(MEMBERS), rng.standard_normal(MEMBERS)
        rows += [
            (
                {"target": f"t{c:02d}", "member": f"t{c:02d}m{m}"},
                None,
                {"y": float(a[c] + f[m])},
                {"x": float(u[c] + e[m])},
            )
            for m in range(MEMBERS)
        ]
    per = CLUSTERS_PER_LOOK * MEMBERS
    return [claim_data(CLUSTERED, rows[: per * (k + 1)]) for k in range(upto)]


def _growing(
    arrays: tuple[np.ndarray, ...],
    rng: np.random.Generator,
    data: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], ClaimData],
    upto: int,
) -> list[ClaimData]:
    """The first `upto` of the 10 growing datasets of (source, target, x, y): the pairs
    in a random order, a tenth more at each look."""
    source, target, x, y = arrays
    order = rng.permutation(source.size)
    cuts = [round(source.size * (k + 1) / LOOKS) for k in range(upto)]
    return [data(source[order[:c]], target[order[:c]], x[order[:c]], y[order[:c]]) for c in cuts]


def crossed_looks(rng: np.random.Generator, upto: int) -> list[ClaimData]:
    """The first `upto` of the 10 growing datasets of one crossed trial."""
    return _growing(crossed_pairs(rng, BODIES), rng, pairs_data, upto)


def shared_looks(rng: np.random.Generator, upto: int) -> list[ClaimData]:
    """The first `upto` of the 10 growing datasets of one shared trial (a body named the
    same in either role)."""
    return _growing(dyadic(rng, BODIES), rng, body_pairs_data, upto)


LOOKS_OF: dict[str, Looks] = {
    "cluster": cluster_looks,
    "crossed": crossed_looks,
    "shared": shared_looks,
}


def _open_ended(scheme: str) -> Callable[[np.random.Generator], bool]:
    spec = association_spec(scheme)

    def trial(rng: np.random.Generator) -> bool:
        return any(e.verdict == "pass" for e in run_looks(spec, LOOKS_OF[scheme](rng, LOOKS)))

    return trial


def _small_level(scheme: str) -> Callable[[np.random.Generator], bool]:
    spec = association_spec(scheme, alpha=SMALL_ALPHA, sequential={"looks": 1})

    def trial(rng: np.random.Generator) -> bool:
        # only the fifth look is tested: the later ones are drawn, never built
        data = LOOKS_OF[scheme](rng, SMALL_LOOK + 1)[SMALL_LOOK]
        return evaluate_claim(spec, data).verdict == "pass"

    return trial


SCENARIOS: list[Scenario] = [
    *(
        Scenario(
            name=f"sequential_schemes.{scheme}.open_ended",
            description=f"{scheme} association on a null, {LOOKS} growing looks under the "
            "open-ended default; counted: a pass at any look",
            trial=_open_ended(scheme),
            nominal=ALPHA / 2,
            bound=BOUND_200,
            fast_datasets=200,
        )
        for scheme in SCHEMES
    ),
    *(
        Scenario(
            name=f"sequential_schemes.{scheme}.small_level",
            description=f"{scheme} association on a null, one test at two-sided "
            f"{SMALL_ALPHA:.4f} (the open-ended look 2); counted: a pass",
            trial=_small_level(scheme),
            nominal=SMALL_ALPHA / 2,
            bound=SMALL_BOUND,
            fast_datasets=SMALL_DATASETS,
        )
        for scheme in SCHEMES
    ),
]
