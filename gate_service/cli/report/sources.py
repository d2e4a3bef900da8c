"""Where our value of an entry comes from: a verdict's field, several verdicts, or a
descriptive computation on an experiment's unit table (or its stored rows).

Unit tables are ``GET /experiments/{name}/units``' rows: ``{unit, measures, covariates}``;
stored rows (``/results``) add ``replicate``. Key and covariate values are compared as
text, so ``k: 6`` in a values file matches the unit key ``"6"`` and ``same_body: true``
the covariate ``True``.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

from scipy import stats

from ..check import judged
from ..errors import CommandError
from .values import SIMPLE, Entry

__all__ = ["Evidence", "Ours", "curve_spearmans", "level_differences", "ours_for", "select"]


@dataclass(frozen=True)
class Ours:
    """Our value for one entry; ``missing`` says why there is none (``ran``: the claim ran)."""

    value: float | None = None
    ci: tuple[float, float] | None = None
    n_units: int | None = None
    verdict: str | None = None
    text: str | None = None
    missing: str | None = None
    ran: bool = True
    #: the verdict as evaluated, before the positive-control precondition (None: as shown)
    evaluated_verdict: str | None = None
    #: whether the claim's positive controls passed; None where it names none
    control_met: bool | None = None
    #: why the control has not passed (the verdict's reason), where it has not
    control_text: str | None = None


@dataclass(frozen=True)
class Evidence:
    """What the service gave: claims by name, answers (a verdict or a refusal), data."""

    claims: Mapping[str, Mapping[str, Any]]
    answers: Mapping[str, Mapping[str, Any]]
    units: Mapping[str, Sequence[Mapping[str, Any]]]
    rows: Mapping[str, Sequence[Mapping[str, Any]]]


def _norm(value: Any) -> str:
    """A key or covariate value as text, so ``6``, ``6.0`` and ``"6"`` match."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value).lower() if str(value) in {"True", "False"} else str(value)


def _field(unit: Mapping[str, Any], name: str) -> Any:
    for part in ("unit", "covariates", "measures"):
        if name in (unit.get(part) or {}):
            return unit[part][name]
    if name == "replicate" and "replicate" in unit:
        return unit["replicate"]
    raise KeyError(name)


def select(units: Sequence[Mapping[str, Any]], where: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    """The units whose key or covariate equals each ``where`` value (a list: any of them)."""
    chosen = []
    for unit in units:
        ok = True
        for name, wanted in where.items():
            allowed = {_norm(w) for w in (wanted if isinstance(wanted, list) else [wanted])}
            try:
                ok = _norm(_field(unit, name)) in allowed
            except KeyError:
                ok = False
            if not ok:
                break
        if ok:
            chosen.append(unit)
    return chosen


def _values(units: Sequence[Mapping[str, Any]], measure: str) -> list[float]:
    return [float(_field(u, measure)) for u in units]


def level_differences(
    units: Sequence[Mapping[str, Any]],
    measure: str,
    factor: str,
    levels: Sequence[Any],
    by: Sequence[str],
) -> list[float]:
    """Per group of ``by`` (sorted): mean at ``levels[0]`` minus mean at ``levels[1]``.

    A group lacking either level is left out.
    """
    high, low = _norm(levels[0]), _norm(levels[1])
    groups: dict[tuple[str, ...], dict[str, list[float]]] = {}
    for unit in units:
        key = tuple(_norm(_field(unit, k)) for k in by)
        level = _norm(_field(unit, factor))
        groups.setdefault(key, {}).setdefault(level, []).append(float(_field(unit, measure)))
    return [
        statistics.fmean(g[high]) - statistics.fmean(g[low])
        for _, g in sorted(groups.items())
        if high in g and low in g
    ]


def curve_spearmans(
    units: Sequence[Mapping[str, Any]], measure: str, x: str, by: Sequence[str]
) -> list[float]:
    """Per group of ``by``: Spearman of ``x`` and the measure (a constant curve gives 0)."""
    groups: dict[tuple[str, ...], list[tuple[float, float]]] = {}
    for unit in units:
        key = tuple(_norm(_field(unit, k)) for k in by)
        groups.setdefault(key, []).append((float(_field(unit, x)), float(_field(unit, measure))))
    out = []
    for _, points in sorted(groups.items()):
        xs, ys = zip(*points, strict=True)
        constant = len(set(xs)) < 2 or len(set(ys)) < 2
        out.append(0.0 if constant else float(stats.spearmanr(xs, ys).statistic))
    return out


def _summary(values: Sequence[float], statistic: str) -> Ours:
    if not values:
        return Ours(missing="no units match", ran=True)
    n = len(values)
    if statistic == "positive":
        k = sum(v > 0 for v in values)
        return Ours(value=float(k), n_units=n, text=f"{k} of {n} positive")
    return Ours(value=statistics.fmean(values), n_units=n)


def _compute(spec: Mapping[str, Any], units: Sequence[Mapping[str, Any]]) -> Ours:
    chosen = select(units, spec.get("where") or {})
    kind, measure = spec["compute"], spec.get("measure", "")
    if not chosen:
        return Ours(missing=f"no units of {spec['experiment']} match {spec.get('where')}")
    values = _values(chosen, measure) if kind in SIMPLE else []
    n = len(chosen)
    if kind == "mean":
        return Ours(value=statistics.fmean(values), n_units=n)
    if kind == "median":
        return Ours(value=statistics.median(values), n_units=n)
    if kind == "se":
        return Ours(value=statistics.stdev(values) / math.sqrt(n), n_units=n)
    if kind in ("fraction_above", "count_above"):
        k = sum(v > float(spec["threshold"]) for v in values)
        return Ours(
            value=k / n if kind == "fraction_above" else float(k), n_units=n, text=f"{k} of {n}"
        )
    if kind == "level_difference":
        diffs = level_differences(chosen, measure, spec["factor"], spec["levels"], spec["by"])
        return _summary(diffs, spec.get("statistic", "mean"))
    if kind == "mean_spearman":
        return _summary(curve_spearmans(chosen, measure, spec["x"], spec["by"]), "mean")
    if kind == "loo_fit":
        return _loo_fit(spec, chosen)
    if kind == "replicate_difference":
        diffs = level_differences(chosen, measure, spec["factor"], spec["levels"], ["replicate"])
        return _summary(diffs, spec.get("statistic", "mean"))
    raise AssertionError(kind)


def _loo_fit(spec: Mapping[str, Any], units: Sequence[Mapping[str, Any]]) -> Ours:
    """Spearman of ``measure`` against the plain leave-one-unit-out predictions of ``model``
    (seed ``seed``) fitted on one indicator, ``feature`` == ``equals``: each unit's
    prediction is the model's own, fitted on the other units (no orientation rule)."""
    import numpy as np

    from ...claims.predictors import out_of_fold

    y = np.array(_values(units, spec["measure"]), dtype=np.float64)
    bit = np.array(
        [[float(_norm(_field(u, spec["feature"])) == _norm(spec["equals"]))] for u in units]
    )
    folds = np.arange(len(units), dtype=np.int64)
    predictions = out_of_fold(spec["model"], bit, y, folds, int(spec.get("seed", 0)))
    rho = float(stats.spearmanr(predictions, y).statistic)
    return Ours(value=rho, n_units=len(units))


def _dig(tree: Any, path: Sequence[Any]) -> Any:
    for part in path:
        if isinstance(tree, dict):
            tree = tree.get(part)
        elif isinstance(tree, list) and isinstance(part, int) and part < len(tree):
            tree = tree[part]
        else:
            return None
    return tree


def _ci(value: Any) -> tuple[float, float] | None:
    return (float(value[0]), float(value[1])) if value else None


def _control(answers: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The positive-control fields of `Ours` for these verdicts (every control must pass)."""
    controls = [a["control"] for a in answers if a.get("control")]
    if not controls:
        return {}
    unmet = [s for c in controls for s in c["controls"] if not s["passed"]]
    text = None
    if unmet:
        names = ", ".join(sorted({s["claim"] for s in unmet}))
        statuses = "; ".join(sorted({s["status"] for s in unmet}))
        text = f"the positive control {names} has not passed (its verdict: {statuses})"
    out: dict[str, Any] = {"control_met": not unmet, "control_text": text}
    if len(controls) == len(answers):  # the verdicts as evaluated, before the precondition
        evaluated = sorted({str(c["verdict"]) for c in controls})
        out["evaluated_verdict"] = "/".join(evaluated)
    return out


def _from_verdict(spec: Mapping[str, Any], answer: Mapping[str, Any]) -> Ours:
    ours = _from_verdict_fields(spec, answer)
    control = _control([answer])
    return replace(ours, **control) if control else ours


def _from_verdict_fields(spec: Mapping[str, Any], answer: Mapping[str, Any]) -> Ours:
    field = spec["field"]
    verdict = judged(answer)
    n: int | None = answer.get("n_units")
    if field == "verdict":
        return Ours(verdict=verdict, n_units=n)
    if field in ("estimate", "n_units"):
        value = answer.get("estimate") if field == "estimate" else n
        ci = _ci(answer.get("ci"))
        return _checked(Ours(value=value, ci=ci, verdict=verdict, n_units=n), answer)
    if field == "metric":
        value = (answer.get("metric") or {}).get("value")
        return _checked(Ours(value=value, verdict=verdict, n_units=n), answer)
    if field == "power":  # the design's minimum detectable effect (80% power)
        value = (answer.get("power") or {}).get("mde")
        return _checked(Ours(value=value, verdict=verdict, n_units=n), answer)
    if field in ("baseline", "gap"):
        found = [b for b in answer.get("baselines") or () if b["name"] == spec["name"]]
        if not found:
            missing = f"no baseline {spec['name']} in the verdict"
            return _checked(Ours(verdict=verdict, n_units=n), answer, missing)
        b = found[0]
        if field == "baseline":
            return _checked(Ours(value=b.get("value"), verdict=verdict, n_units=n), answer)
        ci = _ci(b.get("gap_ci"))
        return _checked(Ours(value=b.get("gap"), ci=ci, verdict=verdict, n_units=n), answer)
    tests = answer.get("tests") or {}
    if field == "test":
        if "n_path" in spec:
            n = _dig(tests, spec["n_path"])
        ci = _ci(_dig(tests, spec["ci_path"])) if "ci_path" in spec else None
        found = _dig(tests, spec["path"])
        value = float(found) if isinstance(found, int | float) else None
        return _checked(Ours(value=value, ci=ci, verdict=verdict, n_units=n), answer)
    if field in ("list", "mean_of"):
        items = _dig(tests, spec["path"]) or []
        xs = [float(i[spec["key"]]) for i in items if i.get(spec["key"]) is not None]
        if not xs:
            return _checked(Ours(verdict=verdict, n_units=n), answer, "the verdict lists none")
        if field == "mean_of":
            return Ours(value=statistics.fmean(xs), n_units=len(xs), verdict=verdict)
        if spec.get("statistic") == "median":
            return Ours(value=statistics.median(xs), n_units=len(xs), verdict=verdict)
        k = sum(x > float(spec["threshold"]) for x in xs)
        return Ours(value=float(k), n_units=len(xs), verdict=verdict, text=f"{k} of {len(xs)}")
    raise CommandError(f"unknown verdict field {field!r}")


def _checked(ours: Ours, answer: Mapping[str, Any], missing: str | None = None) -> Ours:
    """``ours`` with ``missing`` set where it has no value: the verdict's reason."""
    if ours.value is not None and missing is None:
        return ours
    why = missing or f"{answer.get('verdict')}: {answer.get('reason')}"
    return Ours(verdict=ours.verdict, n_units=ours.n_units, missing=why)


def _from_claims(spec: Mapping[str, Any], answers: list[Mapping[str, Any]]) -> Ours:
    ours = _from_claims_fields(spec, answers)
    control = _control(answers)
    return replace(ours, **control) if control else ours


def _from_claims_fields(spec: Mapping[str, Any], answers: list[Mapping[str, Any]]) -> Ours:
    field = spec["field"]
    verdicts = sorted({judged(a) for a in answers})
    verdict = verdicts[0] if len(verdicts) == 1 else "/".join(verdicts)
    if field == "metric_range":  # the claims' metric (e.g. one per random-forest seed)
        metrics = [(a.get("metric") or {}).get("value") for a in answers]
        if any(m is None for m in metrics):
            return Ours(verdict=verdict, missing="a claim gave no metric")
        values = [float(m) for m in metrics if m is not None]
        return Ours(
            value=statistics.fmean(values),
            n_units=answers[0].get("n_units"),
            verdict=verdict,
            text=f"mean of {len(values)}; {min(values):.3f} to {max(values):.3f}",
        )
    estimates = [a.get("estimate") for a in answers]
    if any(e is None for e in estimates):
        return Ours(verdict=verdict, missing="a claim gave no estimate")
    n = answers[0].get("n_units")
    if field == "max_abs_estimate":
        spans = sum(1 for a in answers if a.get("ci") and a["ci"][0] <= 0.0 <= a["ci"][1])
        value = max(abs(float(e)) for e in estimates if e is not None)
        return Ours(
            value=value,
            n_units=n,
            verdict=verdict,
            text=f"{spans} of {len(answers)} intervals contain 0",
        )
    if field == "max_estimate":
        return Ours(
            value=max(float(e) for e in estimates if e is not None), n_units=n, verdict=verdict
        )
    if field == "ci_width_ratio":
        widths = [a["ci"][1] - a["ci"][0] if a.get("ci") else None for a in answers]
        if widths[0] is None or widths[1] is None or widths[1] <= 0:
            return Ours(verdict=verdict, missing="an interval is missing")
        return Ours(
            value=widths[0] / widths[1],
            verdict=verdict,
            text=f"widths {widths[0]:.3f} / {widths[1]:.3f}",
        )
    raise CommandError(f"unknown field {field!r} over several claims")


def ours_for(entry: Entry, evidence: Evidence) -> Ours:
    """Our value for ``entry``, or why there is none (`Ours.missing`)."""
    spec = entry.ours
    if "not_run" in spec:
        return Ours(missing=str(spec["not_run"]), ran=False)
    if "compute" in spec:
        experiment = spec["experiment"]
        # ``rows: true`` computes over the stored rows (one per replicate), e.g. per seed
        by_row = spec["compute"] == "replicate_difference" or spec.get("rows") is True
        source = evidence.rows if by_row else evidence.units
        table = source.get(experiment) or ()
        if not table:
            return Ours(missing=f"no rows of {experiment} in the data", ran=False)
        return _compute(spec, table)
    names = [spec["claim"]] if "claim" in spec else list(spec["claims"])
    answers = []
    for name in names:
        claim = evidence.claims.get(name)
        if claim is None:
            return Ours(missing=f"claim {name} is not in the claim file", ran=False)
        if not evidence.units.get(claim["experiment"]):
            return Ours(missing=f"no rows of {claim['experiment']} in the data", ran=False)
        answers.append(evidence.answers[name])
    refused = [a for a in answers if "refused" in a]
    if refused:
        return Ours(
            verdict="refused",
            text=str(refused[0]["refused"]),
            missing=None if spec.get("field") == "verdict" else "refused",
        )
    if "claim" in spec:
        return _from_verdict(spec, answers[0])
    return _from_claims(spec, answers)
