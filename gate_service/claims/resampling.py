"""From a claim's bootstrap spec to a resampling scheme over a frame, with minimum counts.

Minimum counts (below them the claim is inconclusive, and the reason says
how many are needed):
- units: `MIN_CORRELATION_UNITS` (5) for a correlation, `MIN_PAIRS` (3) for a
  contrast, `MIN_CURVES` (5) for a flatness claim;
- clusters: `MIN_CLUSTERS` (5) levels of every key of a cluster or crossed
  scheme;
- strata: every stratum of a stratified scheme needs `MIN_STRATUM` (2) units
  (a single-unit stratum would always be drawn once and add no variability).

`n_clusters` reports the levels of the cluster key (cluster), the strata
(stratified), and for crossed the smaller of the two keys' level counts (the
binding one for the interval's width); None for iid.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass

import numpy as np

from gate_service.stats import (
    BootstrapOptions,
    BootstrapResult,
    ResamplingScheme,
    make_scheme,
    minimum_detectable_correlation,
    weighted_pearson,
    weighted_spearman,
)
from schemas.claims import ClaimBase
from schemas.verdicts import BootstrapReport, PowerReport

from .base import Inconclusive, finite
from .frame import FloatArray, Frame, IntArray

MIN_CORRELATION_UNITS = 5
MIN_PAIRS = 3
MIN_CURVES = 5
MIN_CLUSTERS = 5
MIN_STRATUM = 2
#: More degenerate (undefined) draws than this fraction make the interval meaningless.
MAX_DEGENERATE_FRACTION = 0.5


@dataclass(frozen=True, eq=False)
class Resampling:
    scheme: ResamplingScheme
    n_clusters: int | None
    report: BootstrapReport


def bootstrap_report(spec: ClaimBase, *, iid: bool = False) -> BootstrapReport:
    return BootstrapReport(
        scheme="iid" if iid else spec.bootstrap.scheme,
        keys=() if iid else tuple(spec.bootstrap.keys),
        n_boot=spec.n_boot,
        seed=spec.seed,
        interval=spec.bootstrap.interval,
    )


def require_units(n: int, minimum: int, what: str) -> None:
    if n < minimum:
        raise Inconclusive(
            f"{n} independent unit{'s' if n != 1 else ''}: {what} needs at least {minimum}"
        )


def resampling(
    spec: ClaimBase,
    frame: Frame,
    *,
    minimum: int,
    what: str,
    keys: Sequence[str] | None = None,
    iid: bool = False,
) -> Resampling:
    """The scheme of `spec.bootstrap` over the frame's units, after the minimum counts.

    Args:
        keys: override the scheme's keys (default `spec.bootstrap.keys`).
        iid: force an iid scheme (flatness resamples curves).

    Raises:
        Inconclusive: too few units, clusters or stratum members.
    """
    n = frame.n
    require_units(n, minimum, what)
    kind = "iid" if iid else spec.bootstrap.scheme
    names = tuple(spec.bootstrap.keys if keys is None else keys)
    report = bootstrap_report(spec, iid=iid)
    if kind == "iid":
        return Resampling(make_scheme("iid", n=n), None, report)
    codes: list[IntArray] = [frame.codes(name) for name in names]
    levels = [int(c.max()) + 1 for c in codes]
    if kind in ("cluster", "crossed"):
        for name, count in zip(names, levels, strict=True):
            if count < MIN_CLUSTERS:
                raise Inconclusive(
                    f"{count} level{'s' if count != 1 else ''} of {name!r}: a {kind} bootstrap "
                    f"needs at least {MIN_CLUSTERS} clusters per key"
                )
        n_clusters = levels[0] if kind == "cluster" else min(levels)
    else:
        sizes = np.bincount(codes[0])
        small = int(np.count_nonzero(sizes < MIN_STRATUM))
        if small:
            raise Inconclusive(
                f"{small} stratum(s) of {names[0]!r} hold fewer than {MIN_STRATUM} units: a "
                f"stratified bootstrap needs at least {MIN_STRATUM} units in every stratum"
            )
        n_clusters = levels[0]
    return Resampling(make_scheme(kind, codes), n_clusters, report)


#: Where `checked` notes each bootstrap while `recording_bootstraps` is active.
_RECORDED: ContextVar[list[tuple[str, BootstrapResult]] | None] = ContextVar(
    "recorded_bootstraps", default=None
)


@contextmanager
def recording_bootstraps() -> Iterator[list[tuple[str, BootstrapResult]]]:
    """Collect ``(what, result)`` of every bootstrap `checked` sees in this context.

    A verdict does not store its draws; the dashboard re-runs the (deterministic)
    evaluation inside this context to draw the bootstrap distribution.
    """
    recorded: list[tuple[str, BootstrapResult]] = []
    token = _RECORDED.set(recorded)
    try:
        yield recorded
    finally:
        _RECORDED.reset(token)


def checked(result: BootstrapResult, what: str) -> BootstrapResult:
    """Refuse an interval built on mostly undefined draws, or an undefined BCa interval."""
    recorded = _RECORDED.get()
    if recorded is not None:
        recorded.append((what, result))
    if result.n_degenerate > MAX_DEGENERATE_FRACTION * result.n_boot:
        raise Inconclusive(
            f"{what} is undefined in {result.n_degenerate} of {result.n_boot} bootstrap draws "
            "(too little variation in the resamples)"
        )
    if finite(result.ci[0]) is None or finite(result.ci[1]) is None:
        raise Inconclusive(
            f"the {result.method} interval of {what} is undefined (the estimate lies outside "
            "the bootstrap distribution); try interval: percentile"
        )
    return result


def bootstrap_entry(result: BootstrapResult) -> dict[str, float | int | None]:
    return {
        "n_degenerate": int(result.n_degenerate),
        "standard_error": finite(result.standard_error),
    }


def rng(spec: ClaimBase) -> np.random.Generator:
    """A fresh generator seeded by the claim's seed: every bootstrap starts from the same draws."""
    return np.random.default_rng(spec.seed)


def options(spec: ClaimBase, *, null: float = 0.0) -> BootstrapOptions:
    """The claim's bootstrap: its n_boot, a fresh `rng(spec)`, its interval, level 1 - alpha.

    Args:
        null: the value `p_boot` tests (a beats_baseline claim's margin).
    """
    return BootstrapOptions(
        rng=rng(spec),
        n_boot=spec.n_boot,
        method=spec.bootstrap.interval,
        level=1.0 - spec.alpha,
        null=null,
    )


def point_correlation(x: FloatArray, y: FloatArray, kind: str) -> float | None:
    """corr(x, y) at unit weights, as the bootstrap computes it; None when undefined."""
    if x.shape[0] < 2:
        return None
    weights = np.ones((1, x.shape[0]))
    if kind == "spearman":
        values = weighted_spearman(x, y, weights).values
    else:
        values = weighted_pearson(x, y, weights).values
    return finite(values[0])


def correlation_power(n: int, alpha: float) -> PowerReport:
    effect = minimum_detectable_correlation(n, alpha=alpha).effect if n >= 4 else None
    return PowerReport(
        mde=finite(effect),
        note=(
            f"minimum detectable correlation at n = {n} independent units "
            f"(80% power, two-sided alpha = {alpha:g})"
        ),
    )
