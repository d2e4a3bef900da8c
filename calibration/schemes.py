"""Calibration of the scheme the design chooses (issue 25 #3, #4, #5; DESIGN §5).

Settings (each scenario named ``schemes.<setting>.<rule>``; the claim is an
association of x and y, ``direction: nonzero``, Pearson, 400 draws; counted:
a pass, a two-sided false pass, nominal 0.05):

- ``dyadic_<B>``: B bodies, all B (B - 1) ordered (source, target) pairs; each
  body's effect enters both of its roles: x = u_s + u_t + e, y = a_s + a_t +
  e' (u, a, e, e' standard normal, independent), so x and y are independent.
  ``before``: ``crossed`` over source and target (separate multiplicities for a
  body's two roles); ``after``: no scheme, the design's ``shared``.
- ``no_scheme_<B>``: B bodies, ordered pairs, separate source and target
  effects (x = u_s + v_t + e, y = a_s + b_t + e', as
  `clusters.crossed_pairs`). ``before``: iid, the old default for a claim
  that named no scheme; ``after``: no scheme, the design's ``shared``.
- ``few_sources``: 4 source bodies x 12 target bodies (never both roles),
  separate effects as above. ``before``: one-way cluster by target (accepted by
  the old code without a warning: the crossing guard wants 5 recurring levels);
  ``after``: the same stated scheme (refused: weaker than the design's
  ``crossed``), and no scheme (the design's crossed: inconclusive, 4 sources).
  Counted: a pass; a refusal or an inconclusive is no pass.

``before`` rows call the evaluator with a ``scheme_exception`` so the new code
runs the old scheme (the old code ran it without one); ``few_sources.before``
calls the stats core as the old evaluator did, which the new one refuses to.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import stats

from gate_service.claims import ClaimData, ClaimRefused, evaluate_claim
from gate_service.stats import BootstrapOptions, bootstrap_correlation, make_scheme
from schemas import ExperimentSpec

from . import Scenario, Trial
from .data import claim_data, claim_spec

N_BOOT = 400
PAIRS = ExperimentSpec.model_validate(
    {
        "name": "calibration.body_pairs.v1",
        "unit_keys": ["source", "target"],
        "measures": {"y": {"type": "real"}},
        "covariates": {"x": "real"},
        "entities": {"source": "body", "target": "body"},
    }
)
EXCEPTION = "calibration: the old rule's scheme, run on purpose"


def _pairs(bodies: int) -> tuple[np.ndarray, np.ndarray]:
    pairs = np.array([(s, t) for s in range(bodies) for t in range(bodies) if s != t])
    return pairs[:, 0], pairs[:, 1]


def dyadic(rng: np.random.Generator, bodies: int) -> tuple[np.ndarray, ...]:
    """(source, target, x, y) of ``dyadic_<B>``: one effect per body in both roles."""
    source, target = _pairs(bodies)
    u, a = rng.normal(size=bodies), rng.normal(size=bodies)
    x = u[source] + u[target] + rng.normal(size=source.size)
    y = a[source] + a[target] + rng.normal(size=source.size)
    return source, target, x, y


def separate(rng: np.random.Generator, sources: int, targets: int | None) -> tuple[np.ndarray, ...]:
    """(source, target, x, y) with separate source and target effects.

    ``targets`` None: ordered pairs of ``sources`` bodies; else sources x targets
    disjoint bodies (target codes offset by ``sources``).
    """
    if targets is None:
        source, target = _pairs(sources)
        levels = sources
    else:
        source, target = (
            np.repeat(np.arange(sources), targets),
            np.tile(np.arange(targets) + sources, sources),
        )
        levels = sources + targets
    u, v = rng.normal(size=levels), rng.normal(size=levels)
    a, b = rng.normal(size=levels), rng.normal(size=levels)
    x = u[source] + v[target] + rng.normal(0.0, 0.5, source.size)
    y = a[source] + b[target] + rng.normal(size=source.size)
    return source, target, x, y


def body_pairs_data(
    source: np.ndarray, target: np.ndarray, x: np.ndarray, y: np.ndarray
) -> ClaimData:
    """Pairs of `PAIRS` (a body named the same in either role) as claim data."""
    rows = [
        ({"source": f"b{s:02d}", "target": f"b{t:02d}"}, None, {"y": float(yi)}, {"x": float(xi)})
        for s, t, xi, yi in zip(source.tolist(), target.tolist(), x, y, strict=True)
    ]
    return claim_data(PAIRS, rows)


def passes(data: ClaimData, **fields: Any) -> bool:
    """Whether the association claim passes; a refusal counts as no pass."""
    spec = claim_spec(
        kind="association",
        experiment=PAIRS.name,
        outcome="y",
        x={"covariate": "x"},
        metric="pearson",
        direction="nonzero",
        n_boot=N_BOOT,
        **fields,
    )
    try:
        return evaluate_claim(spec, data).verdict == "pass"
    except ClaimRefused:
        return False


def few_sources_before(rng: np.random.Generator) -> bool:
    """The old rule on ``few_sources``: the cluster t interval by target (11 df), which
    the new code no longer reaches (the stats core, as the old evaluator called it)."""
    source, target, x, y = separate(rng, 4, 12)
    codes = target - 4
    options = BootstrapOptions(rng=np.random.default_rng(int(rng.integers(2**32))), n_boot=N_BOOT)
    result = bootstrap_correlation(
        x, y, make_scheme("cluster", [codes]), kind="pearson", options=options
    )
    g = 12
    se = result.standard_error * np.sqrt(g / (g - 1))
    half = stats.t.ppf(0.975, g - 1) * se
    return bool(result.estimate - half > 0.0 or result.estimate + half < 0.0)


CROSSED = {"bootstrap": {"scheme": "crossed", "keys": ["source", "target"]}}
IID = {"bootstrap": {"scheme": "iid"}}
BY_TARGET = {"bootstrap": {"scheme": "cluster", "keys": ["target"]}}


def _trial(make: Any, **fields: Any) -> Trial:
    def trial(rng: np.random.Generator) -> bool:
        return passes(body_pairs_data(*make(rng)), **fields)

    return trial


def _scenarios() -> list[Scenario]:
    out: list[Scenario] = []
    for bodies in (7, 10):
        make = lambda rng, b=bodies: dyadic(rng, b)  # noqa: E731
        out += [
            Scenario(
                f"schemes.dyadic_{bodies}.before",
                f"{bodies} bodies, each body's effect in both roles; stated crossed",
                _trial(make, **CROSSED, scheme_exception=EXCEPTION),
                0.05,
                0.08,
                200,
            ),
            Scenario(
                f"schemes.dyadic_{bodies}.after",
                f"{bodies} bodies, each body's effect in both roles; no scheme (shared)",
                _trial(make),
                0.05,
                0.08,
                500,
            ),
        ]
    for bodies in (12,):
        make = lambda rng, b=bodies: separate(rng, b, None)  # noqa: E731
        out += [
            Scenario(
                f"schemes.no_scheme_{bodies}.before",
                f"{bodies} bodies, separate source and target effects; iid (the old default)",
                _trial(make, **IID, scheme_exception=EXCEPTION),
                0.05,
                0.08,
                200,
            ),
            Scenario(
                f"schemes.no_scheme_{bodies}.after",
                f"{bodies} bodies, separate source and target effects; no scheme (shared)",
                _trial(make),
                0.05,
                0.08,
                500,
            ),
        ]
    few = lambda rng: separate(rng, 4, 12)  # noqa: E731
    out += [
        Scenario(
            "schemes.few_sources.before",
            "4 sources x 12 targets; one-way cluster by target, the old code's cluster t",
            few_sources_before,
            0.05,
            0.08,
            300,
        ),
        Scenario(
            "schemes.few_sources.after",
            "4 sources x 12 targets; cluster by target stated without an exception",
            _trial(few, **BY_TARGET),
            0.05,
            0.08,
            300,
        ),
        Scenario(
            "schemes.few_sources.design",
            "4 sources x 12 targets; no scheme (the design's crossed: 4 sources too few)",
            _trial(few),
            0.05,
            0.08,
            300,
        ),
    ]
    return out


SCENARIOS = _scenarios()
