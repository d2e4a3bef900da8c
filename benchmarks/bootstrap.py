"""Benchmark: our weighted bootstrap against scipy.stats.bootstrap, same run.

Statistic: a Spearman difference, spearman(pred_a, y) - spearman(pred_b, y),
with paired resampling of 812 synthetic units (29 sources x 28 targets),
10,000 draws, percentile interval. scipy gets a fair vectorised statistic
(rankdata along the resample axis, then a row-wise Pearson). With the same
seed both draw the same resample indices, so the two intervals agree.
Also timed: the same statistic under the crossed (source x target) scheme.

Timing: five rounds, each running every method once in turn (ours, the draws alone,
scipy, crossed), and each method's best round. Interleaved so that both sides sample the
same stretch of a machine whose speed changes within seconds: run back to back, our three
0.1 s runs fell within half a second and scipy's within ten.

Run: python3 benchmarks/bootstrap.py
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from scipy import stats

from gate_service.stats import (
    BootstrapOptions,
    ResamplingScheme,
    bootstrap_correlation_difference,
    iter_weight_chunks,
    make_scheme,
)

N_SOURCES, N_TARGETS, N_BOOT, ROUNDS, SEED = 29, 28, 10_000, 5, 20240611


def synthetic_units(rng: np.random.Generator) -> dict[str, np.ndarray]:
    """812 (source, target) units: two predictions and a tied proportion outcome."""
    source = np.repeat(np.arange(N_SOURCES), N_TARGETS)
    target = np.tile(np.arange(N_TARGETS), N_SOURCES)
    source_effect = rng.normal(0.0, 0.5, N_SOURCES)[source]
    target_effect = rng.normal(0.0, 0.8, N_TARGETS)[target]
    signal = source_effect + target_effect + rng.normal(0.0, 0.5, source.shape[0])
    success = 1.0 / (1.0 + np.exp(-signal))
    y = rng.binomial(20, success) / 20.0  # proportions out of 20 trials: many ties
    pred_a = signal + rng.normal(0.0, 0.6, source.shape[0])
    pred_b = target_effect + rng.normal(0.0, 0.6, source.shape[0])
    return {"source": source, "target": target, "y": y, "pred_a": pred_a, "pred_b": pred_b}


def _rowwise_pearson(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    u = u - u.mean(axis=-1, keepdims=True)
    v = v - v.mean(axis=-1, keepdims=True)
    return np.sum(u * v, axis=-1) / np.sqrt(np.sum(u * u, axis=-1) * np.sum(v * v, axis=-1))


def scipy_statistic(a: np.ndarray, b: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
    ranked_y = stats.rankdata(y, axis=axis)
    return _rowwise_pearson(stats.rankdata(a, axis=axis), ranked_y) - _rowwise_pearson(
        stats.rankdata(b, axis=axis), ranked_y
    )


def interleaved_best(
    runs: dict[str, Callable[[], tuple[float, float]]],
) -> dict[str, tuple[float, tuple[float, float]]]:
    """Each run's best time over `ROUNDS` rounds that call every run once, in turn; and
    its interval (the same in every round: a fresh generator with the same seed)."""
    best = {name: (float("inf"), (float("nan"), float("nan"))) for name in runs}
    for _ in range(ROUNDS):
        for name, run in runs.items():
            start = time.perf_counter()
            ci = run()
            best[name] = (min(best[name][0], time.perf_counter() - start), ci)
    return best


def main() -> None:
    data = synthetic_units(np.random.default_rng(SEED))
    a, b, y = data["pred_a"], data["pred_b"], data["y"]
    n = y.shape[0]
    iid = make_scheme("iid", n=n)
    crossed = make_scheme("crossed", [data["source"], data["target"]])

    def ours(scheme: ResamplingScheme) -> Callable[[], tuple[float, float]]:
        def run() -> tuple[float, float]:
            result = bootstrap_correlation_difference(
                a,
                b,
                y,
                scheme,
                options=BootstrapOptions(rng=np.random.default_rng(SEED), n_boot=N_BOOT),
            )
            return result.ci

        return run

    def scipy_run() -> tuple[float, float]:
        result = stats.bootstrap(
            (a, b, y),
            scipy_statistic,
            paired=True,
            vectorized=True,
            method="percentile",
            n_resamples=N_BOOT,
            rng=np.random.default_rng(SEED),
        )
        return float(result.confidence_interval.low), float(result.confidence_interval.high)

    def draws_only() -> tuple[float, float]:
        for _ in iter_weight_chunks(iid, n_boot=N_BOOT, rng=np.random.default_rng(SEED)):
            pass
        return float("nan"), float("nan")

    best = interleaved_best(
        {"ours": ours(iid), "draws": draws_only, "scipy": scipy_run, "crossed": ours(crossed)}
    )
    (ours_time, ours_ci), (draws_time, _) = best["ours"], best["draws"]
    (scipy_time, scipy_ci), (crossed_time, crossed_ci) = best["scipy"], best["crossed"]

    print(
        f"n = {n} units ({N_SOURCES} x {N_TARGETS}), B = {N_BOOT}, "
        f"best of {ROUNDS} interleaved rounds"
    )
    print(f"{'method':<34}{'seconds':>9}  95% CI of spearman(a, y) - spearman(b, y)")
    rows = [
        ("scipy.stats.bootstrap (iid)", scipy_time, scipy_ci),
        ("gate weighted bootstrap (iid)", ours_time, ours_ci),
        ("gate weighted bootstrap (crossed)", crossed_time, crossed_ci),
    ]
    for name, seconds, (low, high) in rows:
        print(f"{name:<34}{seconds:>9.3f}  [{low:.6f}, {high:.6f}]")
    print(f"{'  of which iid weight draws':<34}{draws_time:>9.3f}")
    print(f"speed-up over scipy (iid): {scipy_time / ours_time:.1f}x (goal >= 20x)")
    print(f"crossed scheme: {crossed_time:.3f} s (goal < 0.3 s)")


if __name__ == "__main__":
    main()
