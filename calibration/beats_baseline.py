"""Calibration of `beats_baseline` (DESIGN §6): beat every baseline, and honest baselines.

Settings (each scenario named ``beats_baseline.<setting>.<rule>``):

- ``tied_baseline``: 400 targets; the claim's covariate and the target's
  scratch success are equally good noisy copies of what drives the outcome;
  the target's one feature is the claim's covariate plus a little noise, so
  slightly worse and with a narrow gap to the claim. The claim does not beat
  scratch_only, so a pass is a false pass (one-sided, nominal 0.025). The old
  rule tests against the target prior whenever its point metric happens to
  top scratch_only's, and then passes on its narrow gap.
  ``before``: the old rule, the strongest baseline by point estimate and a
  test against it alone; ``after``: the gate (an intersection-union test).
- ``noise_leak``: 6 sources x 7 targets of pure noise, bodies with 13
  features (as the paper's). Counted: the target prior's held-out
  predictions correlate with the outcome with an interval above 0 (an honest predictor of noise does so at most
  2.5% of the time). ``before``: leave-one-unit-out with the out-of-fold
  predictions averaged over units with identical features (the old
  predictors); ``after``: leave-one-unit-out, no averaging (the default);
  ``by_target``: ``baseline_cv: {leave_one_group_out: target}``.
- ``noise_claim``: the same pure-noise pairs; counted: the claim (a
  pair-level covariate) passes. ``before``: the old predictors and the old
  rule; ``after`` and ``by_target``: the gate.
- ``planted_pairs``: the same design with a real pair-level signal (the
  outcome is `PLANTED_SLOPE` x the pair's covariate + noise); counted: the
  claim does not pass (a miss; 1 - power).

- ``own_feature_covariate`` / ``own_feature_fitted`` (issue 25 #1): every ordered
  pair of 29 bodies with 2 features each; the outcome is the target's f0 + a
  source effect + noise; the claim is f0 itself, read as a covariate or by a
  ridge on ``target.f0``. It carries nothing beyond the target prior's inputs,
  so a pass is a false pass. ``before``: the gate without its same-information
  rule (the fitted prior loses to the bare feature on its fitting noise);
  ``after``: the gate.

`target_prior_spearman` gives the target prior's mean Spearman on the noise
pairs under each of the three cross-validations (the study's second column).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from gate_service.claims import ClaimData, evaluate_claim
from gate_service.claims.baselines import Predictions, standard_baselines, zero_baseline
from gate_service.claims.beats_baseline import claim_predictions
from gate_service.claims.frame import FloatArray, Frame, build_frame
from gate_service.claims.resampling import options, point_correlation
from gate_service.stats import (
    BootstrapOptions,
    bootstrap_correlation,
    bootstrap_correlation_difference,
    make_scheme,
)
from schemas import ExperimentSpec
from schemas.claims import BeatsBaselineClaim

from . import Scenario
from .data import claim_data, claim_spec

N_BOOT = 500
BODY = "body"
TIED_UNITS = 400
#: sd of the noise that makes the target's feature from the claim's covariate.
TIED_FEATURE_NOISE = 0.6
N_SOURCES, N_TARGETS = 6, 7
#: Features of each body in the pair designs (the target prior's inputs).
N_FEATURES = 13
#: The planted pair-level slope (outcome sd 1 around it).
PLANTED_SLOPE = 1.0
#: baseline_cv of each rule; "before" is leave-one-unit-out with the old tie averaging.
CV = {"before": None, "after": None, "by_target": {"leave_one_group_out": "target"}}
#: Issue 25 #1's design: every ordered pair of 29 bodies (812), two features a body.
OWN_BODIES, OWN_FEATURES = 29, 2

TIED = ExperimentSpec.model_validate(
    {
        "name": "calibration.tied.v1",
        "unit_keys": ["target"],
        "measures": {"y": {"type": "real"}, "success_scratch": {"type": "real"}},
        "covariates": {"x": "real"},
        "entities": {"target": BODY},
        "roles": {"target": "target", "scratch": "success_scratch", "class": "class"},
    }
)
PAIRS = ExperimentSpec.model_validate(
    {
        "name": "calibration.pairs.v1",
        "unit_keys": ["source", "target"],
        "measures": {"transfer_gain": {"type": "real"}, "success_scratch": {"type": "real"}},
        "covariates": {"distance": "real"},
        "entities": {"source": BODY, "target": BODY},
        "roles": {
            "source": "source",
            "target": "target",
            "scratch": "success_scratch",
            "class": "class",
        },
    }
)
OWN = ExperimentSpec.model_validate(
    {
        "name": "calibration.own_feature.v1",
        "unit_keys": ["source", "target"],
        "measures": {"transfer_gain": {"type": "real"}, "success_scratch": {"type": "real"}},
        "covariates": {"distance": "real", "target_f0": "real"},
        "entities": {"source": BODY, "target": BODY},
        "roles": {
            "source": "source",
            "target": "target",
            "scratch": "success_scratch",
            "class": "class",
        },
    }
)


# ---------------------------------------------------------------- data


def tied_dataset(rng: np.random.Generator) -> ClaimData:
    """x and success_scratch equally good copies of the driver; feature f0 = x + a little noise."""
    driver = rng.normal(size=TIED_UNITS)
    y = driver + rng.normal(size=TIED_UNITS)
    x = driver + rng.normal(size=TIED_UNITS)
    scratch = driver + rng.normal(size=TIED_UNITS)
    feature = x + TIED_FEATURE_NOISE * rng.normal(size=TIED_UNITS)
    names = [f"t{i:02d}" for i in range(TIED_UNITS)]
    rows = [
        ({"target": name}, None, {"y": y[i], "success_scratch": scratch[i]}, {"x": x[i]})
        for i, name in enumerate(names)
    ]
    entities = {BODY: {name: {"features": {"f0": feature[i]}} for i, name in enumerate(names)}}
    return claim_data(TIED, rows, entities)


def pairs_dataset(rng: np.random.Generator, slope: float = 0.0) -> ClaimData:
    """6 sources x 7 targets; outcome = slope x distance (a pair-level covariate) + N(0, 1).

    Bodies have `N_FEATURES` normal features and a class (targets: 3 arms, 4
    legged); each target a scratch success. None of them enters the outcome.
    """
    sources = [f"s{i}" for i in range(N_SOURCES)]
    targets = [f"t{i}" for i in range(N_TARGETS)]
    entities: dict[str, dict[str, Any]] = {BODY: {}}
    for index, name in enumerate(sources + targets):
        features = rng.normal(size=N_FEATURES)
        entities[BODY][name] = {
            "class": "arm" if index % 2 == 0 else "legged",
            "features": {f"f{k}": float(v) for k, v in enumerate(features)},
        }
    scratch = {t: float(rng.uniform(0.0, 1.0)) for t in targets}
    rows = []
    for s in sources:
        for t in targets:
            distance = float(rng.normal())
            gain = slope * distance + float(rng.normal())
            rows.append(
                (
                    {"source": s, "target": t},
                    None,
                    {"transfer_gain": gain, "success_scratch": scratch[t]},
                    {"distance": distance},
                )
            )
    return claim_data(PAIRS, rows, entities)


def own_feature_dataset(rng: np.random.Generator) -> ClaimData:
    """Issue 25 #1: `OWN_BODIES` bodies, every ordered pair; outcome = the target's feature
    f0 + a source effect + N(0, 1) noise (each sd 1); a pair covariate ``distance`` is noise.

    Each body has `OWN_FEATURES` normal features (the target prior's inputs) and a class;
    each row carries ``target_f0``, the target's f0 read as a covariate (constant within
    the target: the target's own information, nothing about the pair).
    """
    bodies = [f"b{i:02d}" for i in range(OWN_BODIES)]
    features = rng.normal(size=(OWN_BODIES, OWN_FEATURES))
    effect = rng.normal(size=OWN_BODIES)
    scratch = rng.uniform(0.0, 1.0, size=OWN_BODIES)
    entities: dict[str, dict[str, Any]] = {
        BODY: {
            name: {
                "class": "arm" if i % 2 == 0 else "legged",
                "features": {f"f{k}": float(v) for k, v in enumerate(features[i])},
            }
            for i, name in enumerate(bodies)
        }
    }
    rows = []
    for i, s in enumerate(bodies):
        for j, t in enumerate(bodies):
            if i == j:
                continue
            distance = float(rng.normal())
            gain = features[j, 0] + effect[i] + float(rng.normal())
            rows.append(
                (
                    {"source": s, "target": t},
                    None,
                    {"transfer_gain": gain, "success_scratch": float(scratch[j])},
                    {"distance": distance, "target_f0": float(features[j, 0])},
                )
            )
    return claim_data(OWN, rows, entities)


def own_claim(predictor: dict[str, Any]) -> BeatsBaselineClaim:
    """A claim on the own-feature pairs with the default baselines, cv and scheme (the
    design's: shared, ordered pairs of one body set)."""
    spec = claim_spec(
        kind="beats_baseline",
        experiment=OWN.name,
        outcome="transfer_gain",
        predictor=predictor,
        metric="spearman",
        n_boot=N_BOOT,
    )
    assert isinstance(spec, BeatsBaselineClaim)
    return spec


#: The own-feature claims: the target's f0 read as a covariate, and a ridge on it.
OWN_PREDICTORS: dict[str, dict[str, Any]] = {
    "covariate": {"covariate": "target_f0"},
    "fitted": {"model": "ridge", "features": ["target.f0"]},
}


def tied_claim() -> BeatsBaselineClaim:
    spec = claim_spec(
        kind="beats_baseline",
        experiment=TIED.name,
        outcome="y",
        predictor={"covariate": "x"},
        baselines=["target_prior", "scratch_only"],
        n_boot=N_BOOT,
    )
    assert isinstance(spec, BeatsBaselineClaim)
    return spec


def pairs_claim(rule: str) -> BeatsBaselineClaim:
    fields: dict[str, Any] = dict(
        kind="beats_baseline",
        experiment=PAIRS.name,
        outcome="transfer_gain",
        predictor={"covariate": "distance"},
        n_boot=N_BOOT,
        # the outcome has no source or target effect: the pairs are independent units
        bootstrap={"scheme": "iid"},
        scheme_exception="the simulated outcome has no source or target effect, so the pairs "
        "are independent units: a calibration of the baselines' protocol, not of the scheme",
    )
    if CV[rule] is not None:
        fields["baseline_cv"] = CV[rule]
    spec = claim_spec(**fields)
    assert isinstance(spec, BeatsBaselineClaim)
    return spec


# ---------------------------------------------------------------- the old code, reimplemented


def averaged_within_targets(values: FloatArray, frame: Frame) -> FloatArray:
    """The old tie rule on these designs: every baseline's features are the target's, so the
    units with identical features are those of one target; each gets their mean prediction."""
    groups = frame.codes("target")
    return np.asarray(
        (np.bincount(groups, weights=values) / np.bincount(groups))[groups], dtype=np.float64
    )


def _competitors(
    spec: BeatsBaselineClaim, data: ClaimData, *, averaged: bool
) -> tuple[Predictions, list[Predictions], FloatArray, Frame]:
    frame = build_frame(spec, data)
    y = frame.numeric(spec.outcome)
    claim = claim_predictions(spec, frame, data, y)
    competing = []
    for baseline in standard_baselines(spec, frame, data, y):
        if not baseline.competes or baseline.values is None:
            continue
        values = baseline.values
        if averaged:
            values = averaged_within_targets(values, frame)
        metric = point_correlation(values, y, spec.metric)
        if metric is not None:
            competing.append(Predictions(baseline.name, values, metric, competes=True))
    return claim, [*competing, zero_baseline()], y, frame


def old_rule_passes(spec: BeatsBaselineClaim, data: ClaimData, *, averaged: bool) -> bool:
    """The old decision: test the claim against the strongest baseline by point metric only."""
    claim, competing, y, frame = _competitors(spec, data, averaged=averaged)
    if claim.values is None or claim.metric is None:
        return False
    strongest = max(competing, key=lambda b: b.metric or 0.0)
    scheme = _scheme(spec, frame)
    bootstrap = options(spec, null=spec.margin)
    if strongest.values is None:
        result = bootstrap_correlation(claim.values, y, scheme, kind=spec.metric, options=bootstrap)
    else:
        result = bootstrap_correlation_difference(
            claim.values, strongest.values, y, scheme, kind=spec.metric, options=bootstrap
        )
    return bool(result.ci[0] > spec.margin)


def _own(rule: str, predictor: dict[str, Any]) -> Callable[[np.random.Generator], bool]:
    """A pass of the own-feature claim; ``before``: the verdict the gate gives without its
    same-information rule (``tests["same_information"]["verdict_without_rule"]``)."""

    def trial(rng: np.random.Generator) -> bool:
        evaluation = evaluate_claim(own_claim(predictor), own_feature_dataset(rng))
        if rule == "before":
            return bool(evaluation.tests["same_information"]["verdict_without_rule"] == "pass")
        return evaluation.verdict == "pass"

    return trial


def _scheme(spec: BeatsBaselineClaim, frame: Frame) -> Any:
    if spec.bootstrap.scheme in (None, "iid"):
        return make_scheme("iid", n=frame.n)
    return make_scheme(spec.bootstrap.scheme, [frame.codes(k) for k in spec.bootstrap.keys])


# ---------------------------------------------------------------- the counted events


def target_prior_values(rule: str, data: ClaimData) -> tuple[FloatArray, FloatArray, Frame]:
    """The target prior's held-out predictions (n,) under `rule`, with y (n,) and the frame."""
    spec = pairs_claim(rule)
    frame = build_frame(spec, data)
    y = frame.numeric(spec.outcome)
    prior = next(b for b in standard_baselines(spec, frame, data, y) if b.name == "target_prior")
    assert prior.values is not None
    values = averaged_within_targets(prior.values, frame) if rule == "before" else prior.values
    return values, y, frame


def _leak(rule: str) -> Callable[[np.random.Generator], bool]:
    def trial(rng: np.random.Generator) -> bool:
        values, y, frame = target_prior_values(rule, pairs_dataset(rng))
        spec = pairs_claim(rule)
        result = bootstrap_correlation(
            values,
            y,
            _scheme(spec, frame),
            kind=spec.metric,
            options=BootstrapOptions(rng=np.random.default_rng(spec.seed), n_boot=N_BOOT),
        )
        return bool(result.ci[0] > 0.0)

    return trial


def _passes(rule: str, data: ClaimData, spec: BeatsBaselineClaim) -> bool:
    if rule == "before":
        return old_rule_passes(spec, data, averaged=spec.experiment == PAIRS.name)
    return evaluate_claim(spec, data).verdict == "pass"


def _tied(rule: str) -> Callable[[np.random.Generator], bool]:
    def trial(rng: np.random.Generator) -> bool:
        return _passes(rule, tied_dataset(rng), tied_claim())

    return trial


def _noise_claim(rule: str) -> Callable[[np.random.Generator], bool]:
    def trial(rng: np.random.Generator) -> bool:
        return _passes(rule, pairs_dataset(rng), pairs_claim(rule))

    return trial


def _planted_miss(rule: str) -> Callable[[np.random.Generator], bool]:
    def trial(rng: np.random.Generator) -> bool:
        return not _passes(rule, pairs_dataset(rng, PLANTED_SLOPE), pairs_claim(rule))

    return trial


def target_prior_spearman(rule: str, datasets: int, seed: int = 0) -> float:
    """The target prior's mean Spearman over `datasets` pure-noise pair datasets under `rule`."""
    rng = np.random.default_rng([seed, datasets])
    values = []
    for _ in range(datasets):
        prior, y, _ = target_prior_values(rule, pairs_dataset(rng))
        metric = point_correlation(prior, y, "spearman")
        values.append(np.nan if metric is None else metric)
    return float(np.nanmean(values))


OWN_RULES = {
    "before": "the gate without its same-information rule (before issue 25 #1)",
    "after": "the gate",
}
RULES = {
    "before": "the old code (strongest baseline only; out-of-fold predictions averaged over ties)",
    "after": "the gate (every baseline; leave-one-unit-out, no averaging)",
    "by_target": "the gate with baseline_cv: {leave_one_group_out: target}",
}


def _rules(
    kind: str,
    description: str,
    trial: Callable[[str], Callable[[np.random.Generator], bool]],
    nominal: float,
    bound: float,
    rules: tuple[str, ...] = tuple(RULES),
) -> list[Scenario]:
    """One scenario of ``kind`` per rule, named ``beats_baseline.{kind}.{rule}``."""
    return [
        Scenario(
            name=f"beats_baseline.{kind}.{rule}",
            description=f"{description}; {RULES[rule]}",
            trial=trial(rule),
            nominal=nominal,
            bound=bound,
        )
        for rule in rules
    ]


SCENARIOS: list[Scenario] = [
    *_rules(
        "tied_baseline",
        "false pass of a claim tied with scratch_only and slightly better than the target "
        "prior (400 targets)",
        _tied, 0.025, 0.04, ("before", "after"),
    ),
    *_rules(
        "noise_leak",
        "the target prior's held-out predictions of pure noise (6 x 7 pairs) correlate with "
        "it, CI above 0",
        _leak, 0.025, 0.04,
    ),
    *_rules(
        "noise_claim",
        "false pass of a pair-level covariate on pure noise (6 x 7 pairs)",
        _noise_claim, 0.025, 0.04,
    ),
    *(
        Scenario(
            name=f"beats_baseline.own_feature_{kind}.{rule}",
            description=f"false pass of the target's own feature f0 ({kind}: "
            f"{OWN_PREDICTORS[kind]}) on {OWN_BODIES} x {OWN_BODIES - 1} pairs whose outcome "
            "is f0 + a source effect + noise (issue 25 #1), default baselines, cv and scheme; "
            + OWN_RULES[rule],
            trial=_own(rule, OWN_PREDICTORS[kind]),
            nominal=0.025,
            bound=0.04,
            fast_datasets=100 if rule == "after" else 20,
        )
        for kind in OWN_PREDICTORS
        for rule in OWN_RULES
    ),
    *_rules(
        "planted_pairs",
        f"miss (1 - power) of a planted pair-level signal (slope {PLANTED_SLOPE}, 6 x 7 pairs)",
        _planted_miss, 0.2, 0.3,
    ),
]  # fmt: skip
