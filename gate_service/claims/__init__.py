"""Claim evaluation: a claim spec and its data -> an `Evaluation` (DESIGN §6).

Public API (what the service calls):

- `validate_against_experiment(spec, experiment)`: at registration, before any
  data exist; raises `ClaimRefused` (HTTP 422) naming the field.
- `needs_rows(spec)`: whether `ClaimData.rows` (raw replicate rows) must be given.
- `decisions_only()`: a context in which evaluations skip their report-only
  extras (the design simulation of units needed), for calibration studies.
- `evaluate_claim(spec, data) -> Evaluation`: deterministic (same spec and data
  give an equal Evaluation); every number finite or None. Raises `ClaimRefused`
  where the data contradict the spec (unequal budgets of a volume-controlled
  contrast, unknown entities, a label that varies within the claim's unit).

One module per kind (beats_baseline, association, best_of, contrast, flatness,
overdispersion, variance_components), each with its `validate` and
`evaluate`, listed once in `registry.KINDS`. Shared: checks (the
registration checks of the common fields), frame (units as arrays),
resampling (schemes, minimum counts, bootstrap options), predictors and
baselines (of beats_baseline), guards.

After the kind (and the guards) have run, `finish` adds what follows from the
finished evaluation, for every kind in one place: `power.design_power` (the
minimum detectable effect of the claim's own design, from the standard error
of the interval that decided) and `deciding.decision_p` (the p its verdict
rests on, which a family adjusts).
"""

from __future__ import annotations

from schemas import ExperimentSpec
from schemas.claims import ClaimBase

from .base import (
    ClaimData,
    ClaimRefused,
    Evaluation,
    Inconclusive,
    RawRow,
    Report,
    decisions_only,
)
from .checks import common
from .deciding import decision_p
from .guards import morphology_varies
from .names import effective_unit, uses_replicates
from .power import design_power
from .registry import kind_of

__all__ = [
    "ClaimData",
    "ClaimRefused",
    "Evaluation",
    "RawRow",
    "decisions_only",
    "evaluate_claim",
    "needs_rows",
    "validate_against_experiment",
]


def validate_against_experiment(spec: ClaimBase, experiment: ExperimentSpec) -> None:
    """Refuse a claim whose names or design do not fit its experiment (raises ClaimRefused)."""
    unit = common(spec, experiment)
    kind_of(spec).validate(spec, experiment, unit)


def needs_rows(spec: ClaimBase, experiment: ExperimentSpec | None = None) -> bool:
    """Whether evaluation needs the raw replicate rows (`ClaimData.rows`).

    True for a kind that reads them (`NEEDS_ROWS`: variance_components, for its
    ANOVA over replicates), for `morphology_varies` (a real measure with one unit
    per target is tested over replicates), and for a unit that includes the
    replicate key. Without `experiment` the last is not decidable, so any
    explicit `unit` counts (rows are then fetched for nothing at worst).
    """
    if kind_of(spec).NEEDS_ROWS or "morphology_varies" in spec.requires:
        return True
    if experiment is None:
        return spec.unit is not None
    return uses_replicates(spec, experiment)


def evaluate_claim(spec: ClaimBase, data: ClaimData) -> Evaluation:
    """Evaluate a validated claim on its data (see the module docstring)."""
    validate_against_experiment(spec, data.experiment)
    report = Report(
        unit=effective_unit(spec, data.experiment),
        unit_exception=spec.unit_exception,
        scheme_exception=spec.scheme_exception,
        ci_level=1.0 - spec.alpha,
    )
    guard_reason: str | None = None
    if "morphology_varies" in spec.requires:
        entry, guard_reason = morphology_varies(spec, data)
        report.tests["homogeneity"] = entry
    try:
        evaluation = kind_of(spec).evaluate(spec, data, report)
    except Inconclusive as error:
        evaluation = report.build("inconclusive", error.reason)
    if guard_reason is not None and evaluation.verdict != "descriptive":
        tests = dict(evaluation.tests)
        tests["homogeneity"] = {**tests["homogeneity"], "verdict_without_guard": evaluation.verdict}
        reason = guard_reason
        if evaluation.verdict == "inconclusive":
            reason = f"{guard_reason}; and {evaluation.reason}"
        evaluation = evaluation.model_copy(
            update={"verdict": "inconclusive", "reason": reason, "tests": tests}
        )
    return finish(spec, evaluation)


def finish(spec: ClaimBase, evaluation: Evaluation) -> Evaluation:
    """What follows from the finished evaluation, for every kind in one place: the power
    of the claim's own design (`power.design_power`) and the p its verdict rests on
    (`deciding.decision_p`, what a family adjusts)."""
    return evaluation.model_copy(
        update={
            "power": design_power(spec, evaluation),
            "decision_p": decision_p(spec, evaluation),
        }
    )
