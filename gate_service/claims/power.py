"""The minimum detectable effect of a claim's own design (`Evaluation.power`, DESIGN §5).

One function, `design_power`, run on every finished evaluation, from the
kind's tests: kinds record the bootstrap standard error of the statistic
they decide on (``tests["bootstrap"]["standard_error"]``) and need nothing else.

- beats_baseline, flatness, contrast: mde = (q_(1-alpha/2) + q_0.8) * SE_boot,
  SE_boot the bootstrap standard error of the deciding statistic under the
  claim's own scheme. It carries the design effect of a cluster or crossed
  bootstrap and the sampling law of the statistic (Spearman's, a difference
  of correlations), which the iid Pearson Fisher-z formula
  tanh((z_(1-alpha/2) + z_0.8) / sqrt(n - 3)) does not: on 812 crossed pairs
  of 29 bodies that formula reports 0.098, where the gate's power at 0.098 is
  about 0.14 (`calibration.power`).
- association: the same on Fisher's z scale,
  tanh((q_(1-alpha/2) + q_0.8) * SE_boot / (1 - r^2)), r the estimate: the
  standard error of r shrinks by 1 - r^2 as |r| grows, so a strong observed
  correlation would otherwise report a small mde. For iid Pearson units this
  is the Fisher-z formula again.
- SE and q follow the interval the kind reports (``tests["bootstrap"]``): a t
  interval over iid units, its sd / sqrt(n) with units - 1 df; a cluster t, the
  bootstrap standard error times sqrt(G / (G - 1)) with G - 1 df; the
  bootstrap's own interval, the bootstrap standard error with Student
  quantiles (G - 1 df) under a cluster scheme, units - 1 df for a mean over
  iid units (contrast pairs, flatness curves), and normal quantiles for a
  correlation or under a crossed scheme (`degrees_of_freedom`).
- contrast: it also needs the sign-flip test to reject, so where the smallest
  sign-flip p attainable at this n is >= alpha no effect of any size can be
  detected, and the mde is null with that reason.
- overdispersion: the minimum detectable variance ratio under a scaled
  chi-square model, chi2_(1-alpha)(df) / chi2_0.2(df).
- variance_components: none (descriptive).

The scenarios of `calibration.power` plant an effect equal to
the reported mde and check that the gate passes about 80% of the datasets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from scipy import stats

from gate_service.stats.median import median_power
from gate_service.stats.power import minimum_detectable_effect, minimum_detectable_variance_ratio
from schemas.claims import ClaimBase
from schemas.verdicts import BootstrapReport, Evaluation, PowerReport

from .base import finite
from .contrast_mde import MULTIPLIERS

POWER = 0.8
#: the contrast's exact sign-flip test enumerates up to this n (contrast.MAX_EXACT_N)
MAX_EXACT_SIGN_FLIP_N = 20
_WHAT = {
    "association": "the {metric}correlation",
    "best_of": "the selected candidate's {metric}correlation",
    "contrast": "the mean paired difference",
    "flatness": "the mean within-curve Spearman",
}
_UNITS = {"contrast": "pairs", "flatness": "curves"}


def _scheme_text(bootstrap: BootstrapReport | None) -> str:
    if bootstrap is None or bootstrap.scheme == "iid":
        return "the iid bootstrap"
    keys = list(bootstrap.keys)
    if bootstrap.scheme == "crossed":
        return f"the crossed bootstrap over {' x '.join(keys)}"
    if bootstrap.scheme == "shared":
        return f"the shared-level bootstrap over {' and '.join(keys)}"
    if bootstrap.scheme == "stratified":
        return f"the bootstrap stratified by {', '.join(keys)}"
    return f"the cluster bootstrap over {', '.join(keys)}"


def _clusters_text(evaluation: Evaluation) -> str:
    count = evaluation.n_clusters
    scheme = evaluation.bootstrap.scheme if evaluation.bootstrap is not None else "iid"
    if count is None or scheme == "iid":
        return ""
    what = {
        "cluster": "clusters",
        "crossed": "levels of the smaller key",
        "stratified": "strata",
        "shared": "levels shared by both keys",
    }
    return f" ({count} {what[scheme]})"


def _what(kind: str, evaluation: Evaluation) -> str:
    metric = evaluation.metric.name if evaluation.metric is not None else ""
    if kind == "beats_baseline":
        return f"the decided {metric or 'correlation'} gap (the claim's minus the baselines')"
    return _WHAT.get(kind, "the estimate").format(metric=f"{metric} " if metric else "")


def degrees_of_freedom(kind: str, evaluation: Evaluation) -> int | None:
    """Student df of the mde's quantiles around a bootstrap standard error; None: normal.

    A cluster scheme: clusters - 1, whatever the statistic, since its standard
    error rests on that many clusters. A crossed scheme: normal, since the
    pigeonhole bootstrap's variance already errs large (t quantiles on top
    gave power 0.91 at 12 bodies). Otherwise a mean over units (contrast,
    flatness): units - 1 (units - strata stratified); a correlation: normal.
    """
    n = evaluation.n_units
    scheme = evaluation.bootstrap.scheme if evaluation.bootstrap is not None else "iid"
    clusters = evaluation.n_clusters
    if scheme == "cluster" and clusters is not None:
        return max(1, clusters - 1)
    if scheme in ("crossed", "shared") or kind not in ("contrast", "flatness"):
        return None
    if scheme == "stratified" and clusters is not None:
        return max(1, n - clusters)
    return max(1, n - 1)


def smallest_sign_flip_p(evaluation: Evaluation) -> float | None:
    """The smallest two-sided sign-flip p attainable at the contrast's n (None: Monte Carlo)."""
    entry = evaluation.tests.get("sign_flip")
    if isinstance(entry, dict) and entry.get("exact") is not None:
        return finite(entry.get("min_attainable_p")) if entry["exact"] else None
    n = evaluation.n_units
    return 2.0 / 2.0**n if 0 < n <= MAX_EXACT_SIGN_FLIP_N else None


def _correlation(kind: str, evaluation: Evaluation) -> float | None:
    """The correlation a correlation claim decides on (its estimate), else None."""
    if kind in ("association", "best_of"):
        r = finite(evaluation.estimate)
        return r if r is not None and abs(r) < 1.0 else None
    return None


@dataclass(frozen=True)
class Scale:
    """The standard error the decided interval is built on, and its quantiles' df."""

    standard_error: float
    df: int | None
    source: str


def deciding_scale(kind: str, evaluation: Evaluation, alpha: float) -> Scale | None:
    """The standard error of the interval that decides, from ``tests["bootstrap"]``.

    The interval a kind reports (``tests["bootstrap"]["interval"]``) may be a t
    interval over iid units (its standard error sd / sqrt(n), recovered from the
    interval's width), a cluster t (the bootstrap standard error scaled by
    sqrt(G / (G - 1)), with G - 1 df; against a crossed bootstrap the wider of
    the two), or the bootstrap's own percentile or BCa interval (the bootstrap
    standard error, df by `degrees_of_freedom`). None where there is none.
    """
    entry = evaluation.tests.get("bootstrap")
    if not isinstance(entry, dict):
        return None
    method = entry.get("interval")
    if method in ("cluster_t", "cluster_t_and_crossed"):
        cluster = entry.get("cluster_t")
        se = finite(cluster.get("standard_error")) if isinstance(cluster, dict) else None
        df = cluster.get("df") if isinstance(cluster, dict) else None
        source = "the cluster t standard error"
        crossed = entry.get("crossed")
        if method == "cluster_t_and_crossed" and isinstance(crossed, dict):
            other = finite(crossed.get("standard_error"))
            if se is not None and other is not None and other > se:
                se, source = other, "the crossed bootstrap standard error (the wider interval)"
        return _scale(se, df, source)
    if method == "t":
        df, ci = entry.get("df"), evaluation.ci
        if not isinstance(df, int) or df < 1 or ci is None:
            return None
        se = (ci[1] - ci[0]) / (2.0 * float(stats.t.ppf(1.0 - alpha / 2.0, df)))
        return _scale(se, df, "the t interval's standard error sd / sqrt(n)")
    se = finite(entry.get("standard_error"))
    return _scale(se, degrees_of_freedom(kind, evaluation), "the bootstrap standard error")


def _scale(se: float | None, df: Any, source: str) -> Scale | None:
    if se is None or not se > 0.0 or not math.isfinite(se):
        return None
    return Scale(se, int(df) if isinstance(df, int) and df >= 1 else None, source)


def _overdispersion_power(alpha: float, evaluation: Evaluation) -> PowerReport:
    entry = evaluation.tests.get("overdispersion")
    df = entry.get("df") if isinstance(entry, dict) else None
    if not isinstance(df, int) or df < 1:
        return PowerReport(
            mde=None, power=POWER, note="no minimum detectable variance ratio: the test has no df"
        )
    ratio = minimum_detectable_variance_ratio(
        df, max(1, evaluation.n_units), alpha=alpha, power=POWER
    ).effect
    return PowerReport(
        mde=finite(ratio),
        power=POWER,
        note=f"a variance ratio below {ratio:.3g} could not be detected with {df} df "
        f"({POWER:.0%} power, alpha = {alpha:g}; the chi-square statistic taken as ratio x "
        f"chi2({df}): chi2_{1 - alpha:g}({df}) / chi2_{1 - POWER:.1f}({df}))",
    )


def _median_power(evaluation: Evaluation, alpha: float) -> PowerReport:
    """``estimand: median``: the shift of a normal sample, sd the differences' sample sd,
    that the sign test and the interval detect 80% of the time (`stats.median_power`)."""
    n = evaluation.n_units
    sd = evaluation.tests.get("differences_sd")
    mde = median_power(n, sd, alpha=alpha, power=POWER) if isinstance(sd, float) else None
    if mde is None:
        return PowerReport(
            mde=None,
            power=POWER,
            note=f"no median shift is detected {POWER:.0%} of the time with {n} pairs "
            f"at alpha = {alpha:g}",
        )
    return PowerReport(
        mde=finite(mde),
        power=POWER,
        note=f"a median shift smaller than {mde:.3g} could not be detected with {n} pairs "
        f"({POWER:.0%} power, two-sided alpha = {alpha:g}): the exact power of the sign test "
        f"and its interval against a shift of a normal sample with sd {sd:.3g}",
    )


def _contrast_power(evaluation: Evaluation, alpha: float, scale: Scale) -> PowerReport | None:
    """The mde of an iid contrast decided on its t interval (n < 60), from the simulated
    multipliers of `contrast_mde` (the whole decision: t interval, sign-flip test and
    skewness guard); None where the table has no entry (then the t formula stands)."""
    entry = evaluation.tests.get("bootstrap")
    if not isinstance(entry, dict) or entry.get("interval") != "t":
        return None
    n = evaluation.n_units
    row = MULTIPLIERS.get(alpha)
    if row is None or n not in row:
        return None
    m = row[n]
    if m is None:
        return PowerReport(
            mde=None,
            power=POWER,
            note=f"no effect is detected {POWER:.0%} of the time with {n} pairs: the skewness "
            "guard alone makes too many symmetric samples inconclusive at this n (simulated, "
            "calibration/contrast_mde.py); add pairs, or state estimand: median",
        )
    mde = m * scale.standard_error
    return PowerReport(
        mde=finite(mde),
        power=POWER,
        standard_error=scale.standard_error,
        note=f"an effect smaller than {mde:.3g} could not be detected with {n} pairs under the "
        f"iid t interval ({POWER:.0%} power, two-sided alpha = {alpha:g}): {m:.3f} x "
        f"{scale.standard_error:.3g}, {scale.source}; {m:.3f} is simulated for the whole "
        "decision (t interval, sign-flip test and skewness guard; calibration/contrast_mde.py)",
    )


def design_power(spec: ClaimBase, evaluation: Evaluation) -> PowerReport | None:
    """The minimum detectable effect of `evaluation`'s claim at its n, for its own design."""
    kind: str = getattr(spec, "kind")  # noqa: B009 - ClaimBase itself declares no kind
    alpha = spec.alpha
    if kind == "best_of":  # decided at the Bonferroni level alpha / m
        alpha = alpha / len(getattr(spec, "candidates"))  # noqa: B009
    if kind == "variance_components":
        return evaluation.power
    if kind == "overdispersion":
        return _overdispersion_power(alpha, evaluation)
    n, units = evaluation.n_units, _UNITS.get(kind, "units")
    if kind == "contrast":
        smallest = smallest_sign_flip_p(evaluation)
        if smallest is not None and smallest >= alpha:
            return PowerReport(
                mde=None,
                power=POWER,
                note=f"an effect of any size could not be detected with {n} {units}: the "
                f"smallest attainable sign-flip p is {smallest:.3g} (>= alpha = {alpha:g})",
            )
    if kind == "contrast" and "sign_test" in evaluation.tests:
        return _median_power(evaluation, alpha)
    scale = deciding_scale(kind, evaluation, alpha)
    if kind == "contrast" and scale is not None:
        calibrated = _contrast_power(evaluation, alpha, scale)
        if calibrated is not None:
            return calibrated
    if scale is None:
        return PowerReport(
            mde=None,
            power=POWER,
            note=f"no minimum detectable effect: no standard error of "
            f"{_what(kind, evaluation)} at n = {n} {units} (the interval was not computed)",
        )
    se, df = scale.standard_error, scale.df
    q = "z" if df is None else "t"
    quantiles = f"({q}_{1 - alpha / 2:g} + {q}_{POWER:g})"
    with_df = "" if df is None else f" ({df} df)"
    what = _what(kind, evaluation)
    r = _correlation(kind, evaluation)
    if r is not None:
        # on Fisher's z scale: the spread of r shrinks as |r| grows, that of atanh(r) does not
        z_mde = minimum_detectable_effect(
            se / (1.0 - r * r), max(1, n), alpha=alpha, power=POWER, df=df
        )
        mde = math.tanh(z_mde.effect)
        formula = (
            f"tanh({quantiles}{with_df} x {se:.3g} / (1 - r^2)), {se:.3g} {scale.source} of "
            f"{what} r = {r:+.3f}"
        )
    else:
        mde = minimum_detectable_effect(se, max(1, n), alpha=alpha, power=POWER, df=df).effect
        formula = f"{quantiles}{with_df} x {se:.3g}, {scale.source} of {what}"
    return PowerReport(
        mde=finite(mde),
        power=POWER,
        standard_error=se,
        note=f"an effect smaller than {mde:.3g} could not be detected with {n} {units}"
        f"{_clusters_text(evaluation)} under {_scheme_text(evaluation.bootstrap)} "
        f"({POWER:.0%} power, two-sided alpha = {alpha:g}): {formula}",
    )
