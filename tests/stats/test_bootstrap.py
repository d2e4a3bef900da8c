"""The bootstrap engine against scipy.stats.bootstrap, and its own contract."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from gate_service.stats import (
    BootstrapOptions,
    bootstrap_correlation,
    bootstrap_correlation_difference,
    bootstrap_mean,
    bootstrap_p_value,
    bootstrap_paired_difference,
    bootstrap_statistic,
    draw_weights,
    make_scheme,
    mean_statistic,
    weighted_pearson,
    weighted_spearman,
)
from gate_service.stats.bootstrap import bootstrap_correlation_gaps
from gate_service.stats.weighted import correlation_difference_statistic


def _spearman_rows(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
    rx = stats.rankdata(x, axis=axis)
    ry = stats.rankdata(y, axis=axis)
    rx = rx - rx.mean(axis=-1, keepdims=True)
    ry = ry - ry.mean(axis=-1, keepdims=True)
    return np.sum(rx * ry, axis=-1) / np.sqrt(np.sum(rx * rx, axis=-1) * np.sum(ry * ry, axis=-1))


@pytest.mark.parametrize("method", ["percentile", "bca"])
def test_mean_equals_scipy_bootstrap_with_the_same_seed(method: str) -> None:
    # same seed -> same resample indices, so the whole distribution and interval agree
    x = np.random.default_rng(0).exponential(size=25)
    options = BootstrapOptions(rng=np.random.default_rng(1), n_boot=2000, method=method)
    ours = bootstrap_mean(x, make_scheme("iid", n=25), options=options)
    theirs = stats.bootstrap(
        (x,),
        np.mean,
        n_resamples=2000,
        rng=np.random.default_rng(1),
        method="BCa" if method == "bca" else "percentile",
    )
    np.testing.assert_allclose(ours.distribution, theirs.bootstrap_distribution, rtol=0, atol=1e-12)
    assert ours.ci[0] == pytest.approx(theirs.confidence_interval.low, abs=1e-12)
    assert ours.ci[1] == pytest.approx(theirs.confidence_interval.high, abs=1e-12)
    assert ours.standard_error == pytest.approx(theirs.standard_error, abs=1e-12)
    assert ours.estimate == pytest.approx(x.mean(), abs=1e-14)


@pytest.mark.parametrize("method", ["percentile", "bca"])
def test_spearman_equals_scipy_paired_bootstrap_with_the_same_seed(method: str) -> None:
    rng = np.random.default_rng(2)
    x = rng.integers(0, 8, 40).astype(float)
    y = np.round(x + rng.normal(0, 3, 40))
    options = BootstrapOptions(rng=np.random.default_rng(3), n_boot=1000, method=method)
    ours = bootstrap_correlation(x, y, make_scheme("iid", n=40), options=options)
    theirs = stats.bootstrap(
        (x, y),
        _spearman_rows,
        paired=True,
        vectorized=True,
        n_resamples=1000,
        rng=np.random.default_rng(3),
        method="BCa" if method == "bca" else "percentile",
    )
    np.testing.assert_allclose(ours.distribution, theirs.bootstrap_distribution, rtol=0, atol=1e-12)
    assert ours.ci[0] == pytest.approx(theirs.confidence_interval.low, abs=1e-12)
    assert ours.ci[1] == pytest.approx(theirs.confidence_interval.high, abs=1e-12)
    assert ours.estimate == pytest.approx(stats.spearmanr(x, y).statistic, abs=1e-12)


def test_bca_agrees_with_scipy_within_monte_carlo_error() -> None:
    x = np.random.default_rng(4).exponential(size=40)
    options = BootstrapOptions(rng=np.random.default_rng(5), n_boot=20_000, method="bca")
    ours = bootstrap_mean(x, make_scheme("iid", n=40), options=options)
    theirs = stats.bootstrap(
        (x,), np.mean, n_resamples=20_000, rng=np.random.default_rng(6), method="BCa"
    ).confidence_interval
    # Different seeds: only Monte Carlo error separates the two. Across seeds the
    # upper BCa endpoint of this skewed case spreads by ~0.03 of the width at
    # B = 20,000 (sd ~0.01), so 0.02 would be a 1.4-sigma test; 0.05 is ~3.3 sigma.
    # With the same seed the two agree to 1e-12 (the tests above).
    width = theirs.high - theirs.low
    assert abs(ours.ci[0] - theirs.low) < 0.05 * width
    assert abs(ours.ci[1] - theirs.high) < 0.05 * width
    assert ours.acceleration is not None and ours.acceleration > 0  # right-skewed data


def test_correlation_difference_uses_the_same_draws_for_both_correlations() -> None:
    rng = np.random.default_rng(7)
    n = 60
    y = rng.integers(0, 6, n).astype(float)
    a = y + rng.normal(0, 1, n)
    b = rng.normal(0, 1, n)
    scheme = make_scheme("iid", n=n)

    def options() -> BootstrapOptions:
        return BootstrapOptions(rng=np.random.default_rng(8), n_boot=500)

    difference = bootstrap_correlation_difference(a, b, y, scheme, options=options())
    first = bootstrap_correlation(a, y, scheme, options=options())
    second = bootstrap_correlation(b, y, scheme, options=options())
    np.testing.assert_allclose(
        difference.distribution, first.distribution - second.distribution, rtol=0, atol=1e-14
    )
    assert difference.estimate == pytest.approx(
        stats.spearmanr(a, y).statistic - stats.spearmanr(b, y).statistic, abs=1e-12
    )


def test_p_value_formula_hand_computed() -> None:
    # (1 + #{<= 0}) = 1, (1 + #{>= 0}) = 5, B = 4: p = 2 * 1 / 5
    assert bootstrap_p_value(np.array([1.0, 2.0, 3.0, 4.0]), 0.0) == pytest.approx(0.4)
    # (1 + 2) and (1 + 4) over B + 1 = 6: p = min(1, 2 * 3 / 6) = 1
    assert bootstrap_p_value(np.array([-1.0, 0.0, 1.0, 2.0, 3.0]), 0.0) == 1.0
    # NaN (degenerate) draws are left out of B
    assert bootstrap_p_value(np.array([np.nan, 1.0, 2.0, 3.0, 4.0]), 0.0) == pytest.approx(0.4)
    assert np.isnan(bootstrap_p_value(np.array([np.nan]), 0.0))
    with pytest.raises(ValueError, match="distribution must be one-dimensional"):
        bootstrap_p_value(np.zeros((2, 2)), 0.0)
    with pytest.raises(ValueError, match="null must be a finite real number"):
        bootstrap_p_value(np.zeros(3), np.nan)


def test_p_boot_in_a_result_follows_the_formula() -> None:
    x = np.random.default_rng(9).normal(0.3, 1.0, 30)
    options = BootstrapOptions(rng=np.random.default_rng(10), n_boot=999, null=0.1)
    result = bootstrap_mean(x, make_scheme("iid", n=30), options=options)
    dist = result.distribution
    expected = min(1.0, 2 * min(1 + np.sum(dist <= 0.1), 1 + np.sum(dist >= 0.1)) / 1000)
    assert result.p_boot == pytest.approx(expected)
    assert result.null == 0.1


@pytest.mark.parametrize("kind", ["iid", "cluster", "crossed", "stratified"])
def test_chunk_size_and_seed_determinism(kind: str) -> None:
    rng = np.random.default_rng(11)
    first = np.repeat(np.arange(6), 5)
    second = np.tile(np.arange(5), 6)
    keys = {"iid": [], "cluster": [first], "crossed": [first, second], "stratified": [second]}[kind]
    scheme = make_scheme(kind, keys, n=30)
    x = rng.integers(0, 4, 30).astype(float)
    y = x + rng.normal(0, 1, 30)

    def options(size: int | None = None, method: str = "bca") -> BootstrapOptions:
        return BootstrapOptions(
            rng=np.random.default_rng(12),
            n_boot=300,
            chunk_size=size,
            method=method,  # type: ignore[arg-type]
        )

    runs = [
        bootstrap_correlation(x, y, scheme, options=options(size)) for size in (None, 1, 37, 300)
    ]
    for run in runs[1:]:
        # integer rank arithmetic: exactly equal whatever the chunking
        np.testing.assert_array_equal(run.distribution, runs[0].distribution)
        assert run.ci == runs[0].ci
    again = bootstrap_correlation(x, y, scheme, options=options())
    np.testing.assert_array_equal(again.distribution, runs[0].distribution)
    assert again.jackknife is not None and again.jackknife.shape == (scheme.n_jackknife,)
    means = [
        bootstrap_mean(y, scheme, options=options(size, "percentile")).distribution
        for size in (None, 7)
    ]
    np.testing.assert_allclose(means[0], means[1], rtol=1e-14, atol=0)


def test_estimate_is_the_statistic_at_unit_weights_for_every_scheme() -> None:
    a = np.arange(12.0) ** 1.5
    b = np.linspace(3.0, 1.0, 12)
    key = np.repeat(np.arange(4), 3)
    other = np.tile(np.arange(3), 4)
    for scheme in (make_scheme("cluster", [key]), make_scheme("crossed", [key, other])):
        options = BootstrapOptions(rng=np.random.default_rng(0), n_boot=50)
        result = bootstrap_paired_difference(a, b, scheme, options=options)
        assert result.estimate == pytest.approx(np.mean(a - b))
        assert result.scheme == scheme.kind
        assert result.n_boot == 50
        assert result.distribution.shape == (50,)
        assert not result.distribution.flags.writeable


def test_degenerate_draws_are_counted_and_skipped() -> None:
    # an incomplete crossed design: units only on the diagonal of a 3 x 3 grid,
    # so a draw whose source and target levels never meet has total weight 0
    key = np.array([0, 1, 2])
    result = bootstrap_mean(
        np.array([1.0, 2.0, 4.0]),
        make_scheme("crossed", [key, key]),
        options=BootstrapOptions(rng=np.random.default_rng(1), n_boot=400),
    )
    assert result.n_degenerate > 0
    assert result.n_degenerate == int(np.sum(np.isnan(result.distribution)))
    assert np.isfinite(result.ci[0]) and np.isfinite(result.standard_error)
    # a constant outcome: every draw is degenerate
    constant = bootstrap_correlation(
        np.arange(5.0),
        np.ones(5),
        make_scheme("iid", n=5),
        options=BootstrapOptions(rng=np.random.default_rng(2), n_boot=20),
    )
    assert constant.n_degenerate == 20
    assert np.isnan(constant.estimate) and np.isnan(constant.ci[0]) and np.isnan(constant.p_boot)


def test_a_generic_statistic() -> None:
    values = np.array([0.0, 1.0, 5.0, 2.0])

    def weighted_max(weights: np.ndarray) -> np.ndarray:
        return np.where(np.asarray(weights) > 0, values, -np.inf).max(axis=1)

    result = bootstrap_statistic(
        weighted_max,
        make_scheme("iid", n=4),
        options=BootstrapOptions(rng=np.random.default_rng(3), n_boot=200),
    )
    assert result.estimate == 5.0
    assert set(np.unique(result.distribution)) <= {0.0, 1.0, 2.0, 5.0}


def test_engine_errors() -> None:
    scheme = make_scheme("iid", n=4)
    rng = np.random.default_rng(0)
    options = BootstrapOptions(rng=rng)
    statistic = mean_statistic([1.0, 2.0, 3.0, 4.0])
    cases = [
        (
            lambda: bootstrap_statistic(3, scheme, options=options),  # type: ignore[arg-type]
            "statistic must be callable",
        ),
        (
            lambda: bootstrap_statistic(statistic, "iid", options=options),  # type: ignore[arg-type]
            "scheme must be a ResamplingScheme",
        ),
        (
            lambda: bootstrap_statistic(statistic, scheme, options={"n_boot": 10}),  # type: ignore[arg-type]
            "options must be a BootstrapOptions, got dict",
        ),
        (lambda: BootstrapOptions(rng=rng, n_boot=1), "n_boot must be at least 2"),
        (lambda: BootstrapOptions(rng=rng, n_boot=2.5), "n_boot must be an integer"),  # type: ignore[arg-type]
        (
            lambda: BootstrapOptions(rng=None),  # type: ignore[arg-type]
            "rng must be a numpy.random.Generator",
        ),
        (
            lambda: BootstrapOptions(rng=rng, method="basic"),  # type: ignore[arg-type]
            "method must be one of",
        ),
        (lambda: BootstrapOptions(rng=rng, level=95), "level must be strictly between 0 and 1"),
        (lambda: BootstrapOptions(rng=rng, null=np.nan), "null must be a finite real number"),
        (lambda: BootstrapOptions(rng=rng, chunk_size=0), "chunk_size must be at least 1"),
        (
            lambda: bootstrap_statistic(statistic, make_scheme("iid", n=5), options=options),
            "statistic is over 4 units but scheme is over 5",
        ),
        (
            lambda: bootstrap_statistic(lambda w: np.zeros(3), scheme, options=options),
            r"statistic must map weights of shape \(b, n\) to values of shape \(b,\)",
        ),
        (
            lambda: bootstrap_mean([1.0, 2.0, 3.0], scheme, options=options),
            r"values must have one value per unit of the scheme \(4\), got 3",
        ),
        (
            lambda: bootstrap_paired_difference([1.0, 2.0], [1.0, 2.0], scheme, options=options),
            "a must have one value per unit",
        ),
        (
            lambda: bootstrap_correlation([1.0, 2.0], [1.0, 2.0], scheme, options=options),
            "x must have one value per unit",
        ),
        (
            lambda: bootstrap_correlation_difference(
                [1.0, 2.0], [1.0, 2.0], [1.0, 2.0], scheme, options=options
            ),
            "y must have one value per unit",
        ),
        (
            lambda: bootstrap_correlation(
                [1.0, 2.0, 3.0, 4.0], [1.0, 2.0, 3.0, 4.0], scheme, kind="tau", options=options
            ),
            "kind must be one of",
        ),
    ]
    for call, message in cases:
        with pytest.raises(ValueError, match=message):
            call()


def test_options_are_normalised_once_and_frozen() -> None:
    options = BootstrapOptions(
        rng=np.random.default_rng(0), n_boot=np.int64(300), level=np.float64(0.9), null=1
    )
    assert type(options.n_boot) is int and options.n_boot == 300
    assert type(options.level) is float and type(options.null) is float
    assert (options.method, options.chunk_size) == ("percentile", None)
    with pytest.raises(AttributeError):
        options.n_boot = 5  # type: ignore[misc]


def test_options_null_sets_the_p_value_and_the_generator_is_consumed() -> None:
    x = np.random.default_rng(13).normal(0.2, 1.0, 20)
    scheme = make_scheme("iid", n=20)
    options = BootstrapOptions(rng=np.random.default_rng(14), n_boot=400, null=0.2)
    first = bootstrap_mean(x, scheme, options=options)
    assert first.null == 0.2 and first.n_boot == 400
    # the generator moved on: the same options object draws other weights next time
    second = bootstrap_mean(x, scheme, options=options)
    assert not np.array_equal(first.distribution, second.distribution)
    fresh = bootstrap_mean(
        x, scheme, options=BootstrapOptions(rng=np.random.default_rng(14), n_boot=400, null=0.2)
    )
    np.testing.assert_array_equal(fresh.distribution, first.distribution)


def _gap_data(n: int = 50, k: int = 3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(21)
    y = rng.normal(size=n)
    claim = y + rng.normal(size=n)
    baselines = y + rng.normal(size=(k, n)) * np.array([[0.8], [1.2], [3.0]])[:k]
    return claim, baselines, y


@pytest.mark.parametrize("kind", ["spearman", "pearson"])
@pytest.mark.parametrize("scheme_kind", ["iid", "cluster"])
def test_correlation_gaps_equal_a_direct_computation_per_draw(kind: str, scheme_kind: str) -> None:
    claim, baselines, y = _gap_data()
    n = y.shape[0]
    scheme = (
        make_scheme("iid", n=n)
        if scheme_kind == "iid"
        else make_scheme("cluster", [np.arange(n) % 10])
    )
    options = BootstrapOptions(rng=np.random.default_rng(4), n_boot=400, null=0.05)
    result = bootstrap_correlation_gaps(
        claim, baselines, y, scheme, kind=kind, zero=True, options=options
    )
    weights = draw_weights(scheme, n_boot=400, rng=np.random.default_rng(4))
    correlate = weighted_spearman if kind == "spearman" else weighted_pearson
    ours = correlate(claim, y, weights).values
    direct = np.stack([ours - correlate(b, y, weights).values for b in baselines] + [ours])
    np.testing.assert_allclose(result.distributions, direct, rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.minimum.distribution, direct.min(axis=0), rtol=0, atol=1e-12)
    assert len(result.gaps) == 4
    for gap, row in zip(result.gaps, direct, strict=True):
        low, high = np.quantile(row, [0.025, 0.975])
        assert gap.ci == pytest.approx((low, high), abs=1e-12)
        assert gap.p_boot == pytest.approx(bootstrap_p_value(row, 0.05), abs=1e-15)
    point = [
        stats.spearmanr(claim, y).statistic if kind == "spearman" else stats.pearsonr(claim, y)[0]
    ]
    others = [
        stats.spearmanr(b, y).statistic if kind == "spearman" else stats.pearsonr(b, y)[0]
        for b in baselines
    ]
    assert result.gaps[-1].estimate == pytest.approx(point[0], abs=1e-12)  # the zero baseline
    assert result.minimum.estimate == pytest.approx(point[0] - max(others), abs=1e-12)
    # the minimum's interval is at least as low as every gap's: the IUT is the stricter test
    assert all(result.minimum.ci[0] <= gap.ci[0] + 1e-12 for gap in result.gaps)


@pytest.mark.parametrize("method", ["percentile", "bca"])
def test_one_gap_is_the_correlation_difference(method: str) -> None:
    claim, baselines, y = _gap_data(k=1)
    scheme = make_scheme("iid", n=y.shape[0])

    def options() -> BootstrapOptions:
        return BootstrapOptions(rng=np.random.default_rng(9), n_boot=300, method=method, null=0.1)

    gaps = bootstrap_correlation_gaps(claim, baselines, y, scheme, options=options())
    difference = bootstrap_correlation_difference(claim, baselines[0], y, scheme, options=options())
    for result in (gaps.gaps[0], gaps.minimum):
        assert np.array_equal(result.distribution, difference.distribution)
        assert result.ci == difference.ci and result.p_boot == difference.p_boot
        assert result.estimate == difference.estimate
    if method == "bca":
        assert gaps.minimum.jackknife is not None and difference.jackknife is not None
        assert np.array_equal(gaps.minimum.jackknife, difference.jackknife)


def test_only_the_zero_baseline_is_the_claims_correlation() -> None:
    claim, _, y = _gap_data()
    scheme = make_scheme("iid", n=y.shape[0])
    gaps = bootstrap_correlation_gaps(
        claim,
        np.empty((0, y.shape[0])),
        y,
        scheme,
        zero=True,
        options=BootstrapOptions(rng=np.random.default_rng(2), n_boot=200),
    )
    alone = bootstrap_correlation(
        claim, y, scheme, options=BootstrapOptions(rng=np.random.default_rng(2), n_boot=200)
    )
    assert np.array_equal(gaps.minimum.distribution, alone.distribution)
    assert gaps.minimum.ci == alone.ci


def test_correlation_gaps_errors() -> None:
    scheme = make_scheme("iid", n=4)
    options = BootstrapOptions(rng=np.random.default_rng(0), n_boot=10)
    y = [1.0, 2.0, 3.0, 4.0]
    cases = [
        (
            lambda: bootstrap_correlation_gaps(y, [y[:3]], y, scheme, options=options),
            r"baselines must have shape \(k, 4\), got \(1, 3\)",
        ),
        (
            lambda: bootstrap_correlation_gaps(
                y, [[1.0, np.nan, 2.0, 3.0]], y, scheme, options=options
            ),
            r"baselines\[0\] must contain only finite values",
        ),
        (
            lambda: bootstrap_correlation_gaps(y, np.empty((0, 4)), y, scheme, options=options),
            "at least one row unless zero=True",
        ),
        (
            lambda: bootstrap_correlation_gaps(y[:3], [y], y, scheme, options=options),
            "claim must have length 4",
        ),
        (
            lambda: bootstrap_correlation_gaps(y, [y], y, make_scheme("iid", n=5), options=options),
            r"y must have one value per unit of the scheme \(5\)",
        ),
        (
            lambda: bootstrap_correlation_gaps(y, [y], y, scheme, kind="tau", options=options),
            "kind must be one of",
        ),
        (
            lambda: bootstrap_correlation_gaps(y, [y], y, scheme, options=None),
            "options must be a BootstrapOptions",
        ),  # type: ignore[arg-type]
    ]
    for call, message in cases:
        with pytest.raises(ValueError, match=message):
            call()


@pytest.mark.parametrize("scheme_kind", ["iid", "cluster", "crossed", "stratified", "shared"])
@pytest.mark.parametrize("ties", ["none", "predictors", "outcome", "both"])
def test_spearman_fast_path_equals_the_generic_engine_exactly(scheme_kind: str, ties: str) -> None:
    # the engine draws Spearman's chunks unit-major in the outcome's order into
    # reused buffers; a plain callable goes through the per-chunk path instead.
    # Integer weights make both exact, so they agree to the last bit.
    rng = np.random.default_rng(21)
    source = np.repeat(np.arange(8), 7)
    target = np.tile(np.arange(7), 8) + 1
    n = source.shape[0]
    keys = {
        "iid": [],
        "cluster": [source],
        "crossed": [source, target],
        "stratified": [target],
        "shared": [source, target],
    }[scheme_kind]
    scheme = make_scheme(scheme_kind, keys, n=n)
    a, b, y = rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
    if ties in ("predictors", "both"):
        a, b = np.round(a * 2), rng.integers(0, 3, n).astype(float)
    if ties in ("outcome", "both"):
        y = rng.binomial(6, 0.4, n) / 6.0

    def options(chunk_size: int | None) -> BootstrapOptions:
        return BootstrapOptions(rng=np.random.default_rng(22), n_boot=700, chunk_size=chunk_size)

    statistic = correlation_difference_statistic(a, b, y)
    generic = bootstrap_statistic(lambda w: statistic(w), scheme, options=options(300))
    for chunk_size in (None, 1, 256, 700):
        fast = bootstrap_correlation_difference(a, b, y, scheme, options=options(chunk_size))
        np.testing.assert_array_equal(fast.distribution, generic.distribution)
        assert fast.ci == generic.ci and fast.estimate == generic.estimate
    gaps = bootstrap_correlation_gaps(
        a, b[np.newaxis, :], y, scheme, zero=True, options=options(None)
    )
    np.testing.assert_array_equal(gaps.distributions[0], generic.distribution)


def test_spearman_fast_path_over_4096_draws_of_weight_equals_the_generic_engine() -> None:
    # a draw of total weight >= 4096 leaves the float32 sums (exact only below it) for
    # float64; both must give the generic path's values exactly
    rng = np.random.default_rng(23)
    n = 4100
    a, b = rng.normal(size=n), rng.normal(size=n)
    y = rng.binomial(10, 0.5, n) / 10.0
    scheme = make_scheme("iid", n=n)
    statistic = correlation_difference_statistic(a, b, y)

    def options() -> BootstrapOptions:
        return BootstrapOptions(rng=np.random.default_rng(24), n_boot=40)

    generic = bootstrap_statistic(lambda w: statistic(w), scheme, options=options())
    fast = bootstrap_correlation_difference(a, b, y, scheme, options=options())
    np.testing.assert_array_equal(fast.distribution, generic.distribution)
