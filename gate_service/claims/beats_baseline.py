"""`beats_baseline`: does a predictor beat the strongest trivial baseline?

The claim's predictor and every standard baseline are fitted once (with the
claim's cross-validation) and held fixed; the bootstrap resamples only the
evaluation: corr(claim, y) - corr(strongest baseline, y) on the same draws.
Passes iff that interval lies above `margin`.

Choices:
- Every standard baseline (target_prior, scratch_only, class_bit) is computed
  wherever the data allow and reported; those named in `spec.baselines`
  compete for the strongest (the best point metric); the others are
  reported with a note. A baseline the data do not allow has value None and
  a note saying why.
- Baselines are fitted "the same way" as the claim: the claim's model and cv
  for a model predictor; for a covariate predictor (no model of its own),
  ridge under leave-one-unit-out.
- target_prior is the same model on the target's features only; it is
  skipped (noted) when the claim's features already are the target's.
- scratch_only uses the measure `requires_measure` (default
  ``success_scratch``) as its single feature.
- class_bit is the indicator "target class == arm" (entity attribute
  ``class`` of the target, else covariate ``target_class``; when no target is
  an arm, the largest class plays "arm"), fitted like the others; with the
  tie rule of `predictors` its predictions take two values, so its metric
  is that of the (oriented) bit itself.
- within_class: the claim's (fixed) predictions correlated with the outcome
  inside the largest class of targets, with its bootstrap interval under
  the claim's scheme. Always reported (tests["within_class"] and a baseline
  entry); it is a pass condition only when "within_class" is listed in
  `spec.baselines`: then an interval not wholly above 0 makes the claim fail.
  Not computable (one class, too few units) does not block the claim.
- `zero_correlation` (value 0) always competes too: a claim must at least beat
  no predictive power. It is the strongest when every computed baseline
  scores at most 0 or none applies.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from gate_service.stats import bootstrap_correlation, bootstrap_correlation_difference
from schemas.claims import BaselineResult, BeatsBaselineClaim, CovariatePredictor, LeaveOneGroupOut

from .base import (
    ClaimData,
    ClaimRefused,
    Evaluation,
    Inconclusive,
    Report,
    interval,
    level_text,
    metric_value,
    plain,
    signed,
)
from .frame import FloatArray, Frame, build_frame
from .names import scratch_measure, source_key, target_key
from .predictors import (
    covariate_predictions,
    cross_validated,
    entity_matrix,
    folds,
    model_predictions,
)
from .resampling import (
    MIN_CORRELATION_UNITS,
    bootstrap_entry,
    checked,
    correlation_power,
    point_correlation,
    resampling,
    rng,
)

STANDARD = ("target_prior", "scratch_only", "class_bit")
#: The trivial baseline of no predictive power (the paper's "zero correlation").
ZERO = "zero_correlation"
ARM = "arm"


def target_classes(frame: Frame, data: ClaimData) -> list[str] | None:
    """Each unit's target class: entity attribute ``class``, else covariate ``target_class``."""
    target = target_key(data.experiment)
    if target is not None and target in data.experiment.entities and target in frame.unit:
        kind = data.experiment.entities[target]
        known = data.entities.get(kind, {})
        names = frame.values(target)
        classes = [known.get(name, {}).get("class") for name in names]
        if all(isinstance(c, str) for c in classes):
            return [str(c) for c in classes]
    if "target_class" in data.experiment.covariates:
        try:
            return [str(v) for v in frame.values("target_class")]
        except ClaimRefused:
            return None
    return None


def _largest(classes: list[str]) -> str:
    counts = Counter(classes)
    return min(counts, key=lambda c: (-counts[c], c))


class _Fitter:
    """Fits a baseline's features the way the claim is fitted."""

    def __init__(self, spec: BeatsBaselineClaim, frame: Frame, y: FloatArray) -> None:
        predictor = spec.predictor
        self.model: str = "ridge"
        self.cv: str | LeaveOneGroupOut = "leave_one_unit_out"
        if not isinstance(predictor, CovariatePredictor):
            self.model, self.cv = predictor.model, predictor.cv
        self.frame, self.y, self.seed = frame, y, spec.seed

    def __call__(self, matrix: FloatArray) -> FloatArray:
        return cross_validated(self.model, matrix, self.y, folds(self.cv, self.frame), self.seed)


def _baseline_predictions(
    name: str, spec: BeatsBaselineClaim, frame: Frame, data: ClaimData, fit: _Fitter
) -> FloatArray:
    """One baseline's out-of-fold predictions; ClaimRefused/Inconclusive say why not."""
    experiment = data.experiment
    if name == "target_prior":
        target = target_key(experiment)
        if target is None or target not in experiment.entities:
            raise Inconclusive("no entity-mapped target key to read target features from")
        if (
            not isinstance(spec.predictor, CovariatePredictor)
            and spec.predictor.features == "target"
        ):
            raise Inconclusive("identical to the claim's predictor (features: target)")
        matrix, _ = entity_matrix(frame, data, target)
        return fit(matrix)
    if name == "scratch_only":
        measure = scratch_measure(spec)
        if measure not in experiment.measures:
            raise Inconclusive(f"the experiment has no measure {measure!r}")
        if measure == spec.outcome:
            raise Inconclusive(f"{measure!r} is the outcome itself")
        return fit(frame.numeric(measure)[:, np.newaxis])
    classes = target_classes(frame, data)
    if classes is None:
        raise Inconclusive("no target class (entity attribute 'class' or covariate 'target_class')")
    positive = ARM if ARM in classes else _largest(classes)
    bit = np.array([c == positive for c in classes], dtype=np.float64)
    if bit.min() == bit.max():
        raise Inconclusive(f"every target is {'an' if positive == ARM else 'of class'} {positive}")
    return fit(bit[:, np.newaxis])


def _within_class(
    spec: BeatsBaselineClaim, frame: Frame, data: ClaimData, claim: FloatArray, y: FloatArray
) -> dict[str, Any]:
    classes = target_classes(frame, data)
    entry: dict[str, Any] = {
        "class": None,
        "n_units": 0,
        "metric": None,
        "ci": None,
        "p_boot": None,
        "note": None,
    }
    if classes is None:
        entry["note"] = "no target class to split by"
        return entry
    if len(set(classes)) < 2:
        entry["note"] = "a single class of targets: the class split removes nothing"
    largest = _largest(classes)
    mask = np.array([c == largest for c in classes])
    entry["class"], entry["n_units"] = largest, int(mask.sum())
    entry["metric"] = point_correlation(claim[mask], y[mask], spec.metric)
    if entry["metric"] is None:
        entry["note"] = f"the correlation is undefined within {largest}"
        return entry
    try:
        sub = resampling(
            spec,
            frame.subset(mask),
            minimum=MIN_CORRELATION_UNITS,
            what=f"a within-{largest} correlation",
        )
        result = checked(
            bootstrap_correlation(
                claim[mask],
                y[mask],
                sub.scheme,
                kind=spec.metric,
                n_boot=spec.n_boot,
                rng=rng(spec),
                method=spec.bootstrap.interval,
                level=1.0 - spec.alpha,
            ),
            f"the within-{largest} correlation",
        )
    except Inconclusive as error:
        entry["note"] = f"no interval: {error.reason}"
        return entry
    entry["ci"], entry["p_boot"] = list(result.ci), result.p_boot
    return entry


def evaluate(spec: BeatsBaselineClaim, data: ClaimData, report: Report) -> Evaluation:
    frame = build_frame(spec, data)
    report.n_units, report.n_rows = frame.n, frame.total_rows
    y = frame.numeric(spec.outcome)
    scheme = resampling(spec, frame, minimum=MIN_CORRELATION_UNITS, what="a correlation")
    report.n_clusters, report.bootstrap = scheme.n_clusters, scheme.report
    report.power = correlation_power(frame.n, spec.alpha)
    if float(y.min()) == float(y.max()):
        raise Inconclusive(f"{spec.outcome} is constant over the {frame.n} units: no correlation")
    experiment = data.experiment
    if isinstance(spec.predictor, CovariatePredictor):
        claim = covariate_predictions(spec.predictor, frame)
    else:
        claim = model_predictions(
            spec.predictor,
            frame,
            data,
            y,
            spec.seed,
            source=source_key(experiment),
            target=target_key(experiment),
        )
    claim_metric = point_correlation(claim, y, spec.metric)
    report.metric = metric_value(spec.metric, claim_metric)
    if claim_metric is None:
        raise Inconclusive("the claim's predictions are constant: its correlation is undefined")

    fit = _Fitter(spec, frame, y)
    predictions: dict[str, FloatArray] = {}
    for name in STANDARD:
        note: str | None = None
        value: float | None = None
        try:
            predictions[name] = _baseline_predictions(name, spec, frame, data, fit)
            value = point_correlation(predictions[name], y, spec.metric)
            if value is None:
                note = "predictions are constant: metric undefined"
        except (Inconclusive, ClaimRefused) as error:
            note = error.reason if isinstance(error, Inconclusive) else str(error)
        if name not in spec.baselines:
            note = "; ".join(filter(None, [note, "reported only: not among the claim's baselines"]))
        report.baselines.append(BaselineResult(name=name, value=value, note=note))

    within = _within_class(spec, frame, data, claim, y)
    report.tests["within_class"] = within
    within_ci = within["ci"]
    ci_note = (
        f"{level_text(spec.alpha)} CI {interval(tuple(within_ci))}" if within_ci else within["note"]
    )
    report.baselines.append(
        BaselineResult(
            name="within_class",
            value=within["metric"],
            note=f"the claim's {spec.metric} within {within['class']} (n = {within['n_units']}): "
            f"{ci_note}; a check, not a competing predictor",
        )
    )

    report.baselines.append(
        BaselineResult(
            name=ZERO,
            value=0.0,
            note="no predictive power: always applicable, so a claim must at least beat 0",
        )
    )
    competing = [
        b
        for b in report.baselines
        if (b.name == ZERO or (b.name in STANDARD and b.name in spec.baselines))
        and b.value is not None
    ]
    # max keeps the first of equal values: a real baseline wins a tie with zero
    strongest = max(competing, key=lambda b: b.value or 0.0)
    report.strongest_baseline = strongest.name
    common = dict(
        kind=spec.metric,
        n_boot=spec.n_boot,
        rng=rng(spec),
        method=spec.bootstrap.interval,
        level=1.0 - spec.alpha,
        null=spec.margin,
    )
    if strongest.name != ZERO:
        result = bootstrap_correlation_difference(
            claim,
            predictions[strongest.name],
            y,
            scheme.scheme,
            **common,  # type: ignore[arg-type]
        )
        what = f"the {spec.metric} difference"
    else:
        result = bootstrap_correlation(claim, y, scheme.scheme, **common)  # type: ignore[arg-type]
        what = f"the claim's {spec.metric}"
    checked(result, what)
    report.tests["bootstrap"] = bootstrap_entry(result)
    report.estimate, report.ci, report.p_boot = result.estimate, result.ci, result.p_boot

    head = (
        f"{spec.metric} {plain(claim_metric)} vs {strongest.name} {plain(strongest.value or 0.0)}: "
        f"difference {signed(result.estimate)}, {level_text(spec.alpha)} CI {interval(result.ci)}"
    )
    if result.ci[0] <= spec.margin:
        return report.build("fail", f"{head} does not lie above the margin {signed(spec.margin)}")
    if "within_class" in spec.baselines and within_ci is not None and within_ci[0] <= 0.0:
        return report.build(
            "fail",
            f"{head} lies above the margin, but within {within['class']} the {spec.metric} "
            f"{plain(within['metric'])} has CI {interval(tuple(within_ci))} not above 0: the "
            "signal does not survive inside one class",
        )
    return report.build("pass", f"{head} lies above the margin {signed(spec.margin)}")
