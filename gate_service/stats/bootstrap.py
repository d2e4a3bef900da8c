"""The bootstrap engine: any weight statistic, any scheme, chunked draws.

A statistic is a callable mapping a weight chunk of shape (b, n) to (b,)
values (NaN for a degenerate draw); the objects in `weighted` are such
callables. The engine evaluates it at unit weights (the estimate), on every
chunk of `iter_weight_chunks` (the distribution) and, for BCa, on the
scheme's jackknife rows. The full B x n matrix is never built.

Bootstrap p-value for the null value theta_0 (two-sided), over the B'
finite draws:

    p_boot = min(1, 2 * min(1 + #{theta* <= theta_0}, 1 + #{theta* >= theta_0}) / (B' + 1))

The +1 terms count the observed data as one more draw, so p_boot is never
0 and its smallest value is 2 / (B' + 1).

Degenerate draws (NaN) stay in `distribution` at their position and are
counted in `n_degenerate`; the interval, standard error and p-value use the
finite draws only. A caller should treat a large `n_degenerate` as a sign
the statistic is ill-defined for this design.

Every public entry point takes the same `BootstrapOptions` (keyword
``options``): the generator, B, the interval method and level, the null
value and the chunk size, validated once when the options are made.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from . import spearman
from .intervals import (
    INTERVAL_METHODS,
    Interval,
    IntervalMethod,
    bca_of_finite,
    percentile_of_finite,
)
from .validation import (
    FloatArray,
    as_float_vector,
    check_choice,
    check_generator,
    check_int,
    check_probability,
    check_real,
    read_only,
)
from .weighted import (
    CORRELATION_KINDS,
    CorrelationStatistic,
    correlation_difference_statistic,
    correlation_statistic,
    correlations_of,
    mean_statistic,
    paired_difference_statistic,
    unit_major,
)
from .weights import (
    ResamplingScheme,
    check_scheme,
    chunk_rows,
    jackknife_chunks,
    unit_major_chunks,
    weight_chunks,
)

WeightStatistic = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True, eq=False)
class BootstrapOptions:
    """How to bootstrap: the draws, the interval and the null (validated when made).

    Attributes:
        rng: the only randomness. The draws consume it, so one options object
            serves one bootstrap: the same seed gives the same draws only for
            a fresh generator (make new options, or ``replace(options,
            rng=...)``, per call).
        n_boot: B, number of draws (>= 2).
        method: "percentile" | "bca".
        level: confidence level in (0, 1).
        null: null value for `BootstrapResult.p_boot`.
        chunk_size: draws per chunk (memory is O(chunk_size x n)); None for
            the default of `chunk_rows`. It never changes the draws; the
            statistic values agree across chunk sizes exactly for the rank
            statistics (integer arithmetic) and to rounding (~1e-16
            relative, BLAS summation order) for means and Pearson.

    Raises:
        ValueError: naming the parameter, e.g. ``n_boot must be at least 2``.
    """

    rng: np.random.Generator = field(repr=False)
    n_boot: int = 10_000
    method: IntervalMethod = "percentile"
    level: float = 0.95
    null: float = 0.0
    chunk_size: int | None = None

    def __post_init__(self) -> None:
        check_generator(self.rng)
        checked = {
            "n_boot": check_int(self.n_boot, "n_boot", minimum=2),
            "method": check_choice(self.method, "method", INTERVAL_METHODS),
            "level": check_probability(self.level, "level"),
            "null": check_real(self.null, "null"),
            "chunk_size": None
            if self.chunk_size is None
            else check_int(self.chunk_size, "chunk_size", minimum=1),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)


def _check_options(options: object) -> BootstrapOptions:
    if not isinstance(options, BootstrapOptions):
        raise ValueError(f"options must be a BootstrapOptions, got {type(options).__name__}")
    return options


@dataclass(frozen=True, eq=False)
class BootstrapResult:
    """A bootstrap estimate with its interval and distribution.

    Attributes:
        estimate: the statistic at unit weights (all ones): the original data.
        ci: (low, high) two-sided interval at `level`.
        level: confidence level.
        method: "percentile" | "bca".
        distribution: (B,) the statistic per draw, in draw order; NaN for
            degenerate draws.
        standard_error: standard deviation (ddof=1) of the finite draws.
        p_boot: two-sided bootstrap p-value for `null` (formula in the module
            docstring).
        null: the null value tested.
        n_boot: B.
        n_degenerate: number of NaN draws.
        scheme: the scheme kind.
        bias_correction: BCa's z0, None for percentile.
        acceleration: BCa's a, None for percentile.
        jackknife: (J,) BCa's leave-one-out values, None for percentile.
    """

    estimate: float
    ci: tuple[float, float]
    level: float
    method: IntervalMethod
    distribution: FloatArray
    standard_error: float
    p_boot: float
    null: float
    n_boot: int
    n_degenerate: int
    scheme: str
    bias_correction: float | None = None
    acceleration: float | None = None
    jackknife: FloatArray | None = None


def bootstrap_p_value(distribution: ArrayLike, null: float = 0.0) -> float:
    """Two-sided bootstrap p-value for `null` (formula in the module docstring).

    Args:
        distribution: (B,) bootstrap values; NaN entries (degenerate draws)
            are left out of B.
        null: the null value.

    Returns:
        p in (0, 1], or NaN when no draw is finite.
    """
    try:
        values = np.asarray(distribution, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError("distribution must be an array of real numbers") from error
    if values.ndim != 1:
        raise ValueError(f"distribution must be one-dimensional, got shape {values.shape}")
    return _p_value(values, check_real(null, "null"))


def _p_value(distribution: FloatArray, null: float) -> float:
    finite = distribution[np.isfinite(distribution)]
    if finite.shape[0] == 0:
        return float("nan")
    at_most = 1 + np.count_nonzero(finite <= null)
    at_least = 1 + np.count_nonzero(finite >= null)
    return float(min(1.0, 2.0 * min(at_most, at_least) / (finite.shape[0] + 1)))


def _evaluate(statistic: WeightStatistic, weights: np.ndarray) -> FloatArray:
    values = np.asarray(statistic(weights), dtype=np.float64)
    if values.shape != (weights.shape[0],):
        raise ValueError(
            f"statistic must map weights of shape (b, n) to values of shape (b,); "
            f"got {values.shape} for b = {weights.shape[0]}"
        )
    return values


def bootstrap_statistic(
    statistic: WeightStatistic, scheme: ResamplingScheme, *, options: BootstrapOptions
) -> BootstrapResult:
    """Bootstrap any weight statistic under a scheme.

    Args:
        statistic: callable, weights (b, n) -> values (b,); NaN marks a
            degenerate draw. Must be deterministic.
        scheme: from `make_scheme`, over the same n units as the statistic.
        options: `BootstrapOptions`; a fresh generator with the same seed
            gives the same draws (and, for a fixed chunk_size, the same
            result byte for byte).

    Returns:
        `BootstrapResult`.
    """
    if not callable(statistic):
        raise ValueError("statistic must be callable: weights (b, n) -> values (b,)")
    check_scheme(scheme)
    options = _check_options(options)
    n_boot, rng = options.n_boot, options.rng
    rows = chunk_rows(options.chunk_size, scheme.n_units)
    n_units = getattr(statistic, "n_units", scheme.n_units)
    if n_units != scheme.n_units:
        raise ValueError(f"statistic is over {n_units} units but scheme is over {scheme.n_units}")

    estimate = float(_evaluate(statistic, np.ones((1, scheme.n_units)))[0])
    distribution = np.empty(n_boot, dtype=np.float64)
    if isinstance(statistic, CorrelationStatistic) and statistic.kind == "spearman":
        start = 0
        for values in _spearman_draws(statistic, scheme, n_boot, rng, options.chunk_size):
            width = values[0].shape[0]
            window = distribution[start : start + width]
            if len(values) == 1:
                window[...] = values[0]
            else:
                np.subtract(values[0], values[1], out=window)
            start += width
    else:
        start = 0
        for chunk in weight_chunks(scheme, n_boot, rng, rows):
            distribution[start : start + chunk.shape[0]] = _evaluate(statistic, chunk)
            start += chunk.shape[0]

    jackknife: FloatArray | None = None
    if options.method == "bca":
        jackknife = np.concatenate(
            [_evaluate(statistic, left_out) for left_out in jackknife_chunks(scheme, rows)]
        )
    return _summarise(estimate, distribution, jackknife, options, scheme.kind)


def _spearman_draws(
    statistic: CorrelationStatistic,
    scheme: ResamplingScheme,
    n_boot: int,
    rng: np.random.Generator,
    chunk_size: int | None,
) -> Iterator[list[FloatArray]]:
    """Per chunk, corr(predictor_k, y) for each predictor: the Spearman fast path.

    The draws come unit-major in the statistic's row order (the outcome's
    sort order), into buffers reused across chunks; the values equal the
    statistic called on `weight_chunks`' chunks exactly (integer weights).
    """
    plan = statistic._plan
    workspace = spearman.Workspace()
    rows = chunk_rows(chunk_size, scheme.n_units, rank=True)
    for weights in unit_major_chunks(scheme, n_boot, rng, rows, plan.unit_order):
        yield spearman.correlations(plan, weights, workspace, integer_weights=True)


def _summarise(
    estimate: float,
    distribution: FloatArray,
    jackknife: FloatArray | None,
    options: BootstrapOptions,
    scheme_kind: str,
) -> BootstrapResult:
    """The result of one statistic: its (B,) draws and, for BCa, its (J,) jackknife values."""
    n_boot, level, null = options.n_boot, options.level, options.null
    finite = distribution[np.isfinite(distribution)]
    interval: Interval
    if options.method == "bca":
        assert jackknife is not None
        interval = bca_of_finite(finite, estimate, jackknife[np.isfinite(jackknife)], level)
    else:
        interval = percentile_of_finite(finite, level)

    return BootstrapResult(
        estimate=estimate,
        ci=(interval.low, interval.high),
        level=level,
        method=interval.method,
        distribution=read_only(distribution),
        standard_error=float(np.std(finite, ddof=1)) if finite.shape[0] > 1 else float("nan"),
        p_boot=_p_value(distribution, null),
        null=null,
        n_boot=n_boot,
        n_degenerate=int(n_boot - finite.shape[0]),
        scheme=scheme_kind,
        bias_correction=interval.bias_correction,
        acceleration=interval.acceleration,
        jackknife=None if jackknife is None else read_only(jackknife),
    )


def _check_length(n: int, scheme: ResamplingScheme, name: str) -> None:
    check_scheme(scheme)
    if n != scheme.n_units:
        raise ValueError(
            f"{name} must have one value per unit of the scheme ({scheme.n_units}), got {n}"
        )


def bootstrap_mean(
    values: ArrayLike, scheme: ResamplingScheme, *, options: BootstrapOptions
) -> BootstrapResult:
    """Bootstrap the mean of per-unit `values` (n,) under `scheme` (over the same n units)."""
    statistic = mean_statistic(values)
    _check_length(statistic.n_units, scheme, "values")
    return bootstrap_statistic(statistic, scheme, options=options)


def bootstrap_paired_difference(
    a: ArrayLike, b: ArrayLike, scheme: ResamplingScheme, *, options: BootstrapOptions
) -> BootstrapResult:
    """Bootstrap the mean paired difference mean(a - b); a, b of shape (n,), paired by unit."""
    statistic = paired_difference_statistic(a, b)
    _check_length(statistic.n_units, scheme, "a")
    return bootstrap_statistic(statistic, scheme, options=options)


def bootstrap_correlation(
    x: ArrayLike,
    y: ArrayLike,
    scheme: ResamplingScheme,
    *,
    kind: str = "spearman",
    options: BootstrapOptions,
) -> BootstrapResult:
    """Bootstrap corr(x, y), x and y of shape (n,); kind "spearman" | "pearson"."""
    statistic = correlation_statistic(x, y, kind=kind)
    _check_length(statistic.n_units, scheme, "x")
    return bootstrap_statistic(statistic, scheme, options=options)


def bootstrap_correlation_difference(
    a: ArrayLike,
    b: ArrayLike,
    y: ArrayLike,
    scheme: ResamplingScheme,
    *,
    kind: str = "spearman",
    options: BootstrapOptions,
) -> BootstrapResult:
    """Bootstrap corr(a, y) - corr(b, y) on the same draws; a, b, y of shape (n,).

    This is `beats_baseline`'s contrast: a = the claim's predictions, b =
    the baseline's, y = the outcome.
    """
    statistic = correlation_difference_statistic(a, b, y, kind=kind)
    _check_length(statistic.n_units, scheme, "y")
    return bootstrap_statistic(statistic, scheme, options=options)


@dataclass(frozen=True, eq=False)
class CorrelationGapsResult:
    """The gaps corr(claim, y) - corr(baseline_j, y) and their minimum, on one set of draws.

    Attributes:
        gaps: one `BootstrapResult` per baseline: the k rows of `baselines` in
            order, then the zero baseline (gap = corr(claim, y)) when
            ``zero=True``; each has its own interval and p_boot for the
            options' null.
        minimum: the minimum over those gaps within each draw (NaN where any
            gap is NaN): the intersection-union statistic. Its interval lying
            above a margin implies every gap's percentile interval does.
        distributions: (m, B) the gap per baseline and draw (m = k + zero),
            the rows of `gaps`' distributions.
    """

    gaps: tuple[BootstrapResult, ...]
    minimum: BootstrapResult
    distributions: FloatArray


def _check_baselines(baselines: ArrayLike, n: int) -> tuple[FloatArray, ...]:
    try:
        matrix = np.asarray(baselines, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError("baselines must be an array of real numbers") from error
    if matrix.ndim != 2 or matrix.shape[1] != n:
        raise ValueError(f"baselines must have shape (k, {n}), got {matrix.shape}")
    return tuple(as_float_vector(row, f"baselines[{j}]", n=n) for j, row in enumerate(matrix))


def bootstrap_correlation_gaps(
    claim: ArrayLike,
    baselines: ArrayLike,
    y: ArrayLike,
    scheme: ResamplingScheme,
    *,
    kind: str = "spearman",
    zero: bool = False,
    options: BootstrapOptions,
) -> CorrelationGapsResult:
    """Bootstrap corr(claim, y) - corr(b_j, y) for every baseline b_j, and their minimum.

    `beats_baseline`'s intersection-union test: the claim beats every
    baseline when the interval of the per-draw minimum gap lies above the
    margin. All gaps come from one set of draws (one weight matrix), so the
    minimum is taken within each draw. For k = 1 and ``zero=False`` the one
    gap equals `bootstrap_correlation_difference` on the same options.

    Args:
        claim: (n,) the claim's predictions.
        baselines: (k, n) one row of predictions per baseline (k may be 0
            when ``zero=True``).
        y: (n,) the outcome.
        scheme: over the same n units.
        kind: "spearman" | "pearson".
        zero: also compare with the zero baseline (correlation 0, no
            predictions): its gap is corr(claim, y), listed last.
        options: `BootstrapOptions`; its null is the p_boot null of every
            gap and of the minimum.

    Returns:
        `CorrelationGapsResult` with m = k + zero gaps.
    """
    outcome = as_float_vector(y, "y", min_size=2)
    n = outcome.shape[0]
    predictions = as_float_vector(claim, "claim", n=n)
    rows = _check_baselines(baselines, n)
    if not rows and not zero:
        raise ValueError("baselines must have at least one row unless zero=True")
    _check_length(n, scheme, "y")
    options = _check_options(options)
    checked_kind = check_choice(kind, "kind", CORRELATION_KINDS)
    # one statistic over every predictor: the outcome is ranked once per chunk, not k + 1 times
    statistic = correlations_of((predictions, *rows), outcome, checked_kind)
    m = len(rows) + int(zero)

    def gaps(weights: np.ndarray) -> FloatArray:
        """(b, n) weights -> (m, b) gaps."""
        matrix = unit_major(weights, n)
        if checked_kind == "spearman":
            correlations = statistic._spearman(matrix)
        else:
            correlations = statistic._pearson(matrix)
        claim_values = correlations[0]
        out = [claim_values - other for other in correlations[1:]]
        if zero:
            out.append(claim_values)
        return np.stack(out)

    chunk = chunk_rows(options.chunk_size, n)
    estimates = gaps(np.ones((1, n)))[:, 0]
    distributions = np.empty((m, options.n_boot), dtype=np.float64)
    start = 0
    if checked_kind == "spearman":
        for correlations in _spearman_draws(
            statistic, scheme, options.n_boot, options.rng, options.chunk_size
        ):
            width = correlations[0].shape[0]
            window = distributions[:, start : start + width]
            for row, other in enumerate(correlations[1:]):
                np.subtract(correlations[0], other, out=window[row])
            if zero:
                window[-1] = correlations[0]
            start += width
    else:
        for weights in weight_chunks(scheme, options.n_boot, options.rng, chunk):
            distributions[:, start : start + weights.shape[0]] = gaps(weights)
            start += weights.shape[0]
    jackknife: FloatArray | None = None
    if options.method == "bca":
        jackknife = np.concatenate(
            [gaps(left_out) for left_out in jackknife_chunks(scheme, chunk)], axis=1
        )
    per_gap = tuple(
        _summarise(
            float(estimates[j]),
            distributions[j],
            None if jackknife is None else jackknife[j],
            options,
            scheme.kind,
        )
        for j in range(m)
    )
    minimum = _summarise(
        float(estimates.min()),
        distributions.min(axis=0),
        None if jackknife is None else jackknife.min(axis=0),
        options,
        scheme.kind,
    )
    return CorrelationGapsResult(per_gap, minimum, read_only(distributions))
