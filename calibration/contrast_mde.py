"""The contrast's honest mde: the effect its whole decision detects 80% of the time.

An iid contrast below `T_INTERVAL_BELOW` pairs passes only if three things hold: its t
interval excludes 0, its sign-flip test has p < alpha, and (from `SKEW_GUARD_FROM` pairs)
its sample skewness is not beyond `skew_limit(n)` against the claimed side. The t
formula (t_(1-alpha/2) + t_0.8) x sd / sqrt(n) is the mde of the first alone; the other
two cost power (0.73 at its mde at n = 20, issue 25 #7). The skewness of a normal
sample does not depend on the effect (it is shift invariant), so the guard blocks the
same share of samples at every effect size: where that share exceeds 20% no effect is
detected 80% of the time.

`multipliers` simulates normal differences d = delta + z, z ~ N(0, 1)^n (the decision
is scale invariant), and finds for each sample the least delta at which it passes (the
t threshold in closed form, then the sign-flip test by bisection above it), so that the
power at delta is the share of samples whose threshold is at most delta. The effect of
80% power, delta_0.8, is returned as the multiplier m(n) of the t interval's standard
error sd / sqrt(n) that the gate reports: mde = m(n) x sd / sqrt(n), m(n) = delta_0.8 x
sqrt(n) / c4(n), since E[sd] = c4(n) x sigma. None: no effect reaches 80%.

The sign-flip p is computed here by meet-in-the-middle (exact, n <= 20) or over one
fixed set of 10,000 sign patterns (n > 20; the gate draws its own), checked against
`stats.significance.sign_flip_test` on every n by `check_sign_flip`.

    python -m calibration.contrast_mde            # prints the table (both alphas)
    python -m calibration.contrast_mde --write    # and writes gate_service/claims/contrast_mde.py
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from scipy import special, stats

from gate_service.claims.contrast import MAX_EXACT_N, SKEW_GUARD_FROM, skew_limit
from gate_service.claims.resampling import T_INTERVAL_BELOW
from gate_service.stats.significance import sign_flip_test

POWER = 0.8
ALPHAS = (0.05, 0.01)
#: The n the table covers: every iid n below the t interval's limit.
NS = tuple(range(2, T_INTERVAL_BELOW))
DATASETS = 2000
SEED = 2026
MC_PATTERNS = 10_000
TABLE = Path(__file__).resolve().parents[1] / "gate_service" / "claims" / "contrast_mde.py"


def c4(n: int) -> float:
    """E[sd] / sigma for n normal values (the sd with n - 1 in the denominator)."""
    return math.sqrt(2.0 / (n - 1)) * math.exp(special.gammaln(n / 2) - special.gammaln((n - 1) / 2))


class SignFlip:
    """The two-sided sign-flip p of samples delta + z of one n, fast (see the module text).

    `at(z)` precomputes what does not depend on delta (each pattern's signed sums of z
    and of the ones), so that `p(delta)` costs one pass over the patterns.
    """

    def __init__(self, n: int, rng: np.random.Generator) -> None:
        self.n = n
        self.exact = n <= MAX_EXACT_N
        if self.exact:
            self.left = n // 2
            self.a = _signed_sums_matrix(self.left)  # (2^left, left)
            self.b = _signed_sums_matrix(n - self.left)
            self.a_ones, self.b_ones = self.a.sum(axis=1), self.b.sum(axis=1)
        else:
            self.signs = rng.choice(np.array([-1.0, 1.0]), size=(MC_PATTERNS, n))
            self.ones = self.signs.sum(axis=1)

    def at(self, z: np.ndarray) -> None:
        self.z = z
        if self.exact:
            self.za, self.zb = self.a @ z[: self.left], self.b @ z[self.left :]
        else:
            self.zs = self.signs @ z

    def p(self, delta: float) -> float:
        d = delta + self.z
        observed = abs(float(d.sum()))
        threshold = observed - 1e-9 * float(np.abs(d).sum())
        if not self.exact:
            count = int(np.count_nonzero(np.abs(delta * self.ones + self.zs) >= threshold))
            return (1 + count) / (1 + MC_PATTERNS)
        sa = delta * self.a_ones + self.za
        sb = np.sort(delta * self.b_ones + self.zb)
        # |a + b| >= T  <=>  b >= T - a  or  b <= -T - a
        upper = sb.size - np.searchsorted(sb, threshold - sa, side="left")
        lower = np.searchsorted(sb, -threshold - sa, side="right")
        return int(upper.sum() + lower.sum()) / 2.0**self.n


def _signed_sums_matrix(k: int) -> np.ndarray:
    """Every sign pattern of k values, (2^k, k) of +-1 (one row of ones for k = 0)."""
    if k == 0:
        return np.ones((1, 0))
    bits = (np.arange(2**k)[:, None] >> np.arange(k)) & 1
    return np.where(bits == 1, -1.0, 1.0)


def check_sign_flip(n: int, samples: int = 5, seed: int = 0) -> None:
    """The fast exact p equals the gate's `sign_flip_test` (n <= 20); raises otherwise."""
    rng = np.random.default_rng([seed, n])
    flip = SignFlip(n, rng)
    if not flip.exact:
        return
    for _ in range(samples):
        z, delta = rng.normal(size=n), float(rng.uniform(0.0, 1.0))
        flip.at(z)
        ours, theirs = flip.p(delta), sign_flip_test(delta + z, max_exact_n=MAX_EXACT_N).p
        if abs(ours - theirs) > 1e-12:
            raise AssertionError(f"n = {n}: fast sign-flip p {ours} != the gate's {theirs}")


def thresholds(n: int, alpha: float, datasets: int, seed: int) -> tuple[np.ndarray, float]:
    """Per normal sample, the least effect at which the gate passes it ``greater`` (inf
    where the skewness guard refuses it, or no effect can pass); and the guard's share."""
    rng = np.random.default_rng([seed, n, round(alpha * 1e6)])
    flip = SignFlip(n, rng)
    z = rng.normal(size=(datasets, n))
    if n < 2 or (flip.exact and 2.0 / 2.0**n >= alpha):
        return np.full(datasets, np.inf), 0.0
    crit = float(stats.t.ppf(1.0 - alpha / 2.0, n - 1))
    mean, sd = z.mean(axis=1), z.std(axis=1, ddof=1)
    t_threshold = crit * sd / math.sqrt(n) - mean
    guarded = np.zeros(datasets, dtype=bool)
    if SKEW_GUARD_FROM <= n < T_INTERVAL_BELOW:
        guarded = stats.skew(z, axis=1, bias=False) < -skew_limit(n)
    out = np.full(datasets, np.inf)
    for i in np.flatnonzero(~guarded):
        flip.at(z[i])
        low = float(t_threshold[i]) + 1e-12
        if flip.p(low) < alpha:
            out[i] = low
            continue
        high = low + 0.25
        while flip.p(high) >= alpha:
            low, high = high, high + 0.25
        for _ in range(14):  # bisection to 0.25 / 2^14 of sd
            middle = 0.5 * (low + high)
            if flip.p(middle) < alpha:
                high = middle
            else:
                low = middle
        out[i] = high
    return out, float(guarded.mean())


def multiplier(
    n: int, alpha: float, datasets: int = DATASETS, seed: int = SEED
) -> tuple[float | None, float]:
    """m(n), the mde being m x sd / sqrt(n) (None where no effect reaches 80% power), and
    the share of samples the skewness guard refuses."""
    least, guard = thresholds(n, alpha, datasets, seed)
    k = math.ceil(POWER * datasets)
    ordered = np.sort(least)
    if not math.isfinite(ordered[k - 1]):
        return None, guard
    return float(ordered[k - 1] * math.sqrt(n) / c4(n)), guard


def t_formula(n: int, alpha: float) -> float:
    """The t formula's multiplier, t_(1-alpha/2, n-1) + t_(0.8, n-1)."""
    return float(stats.t.ppf(1.0 - alpha / 2.0, n - 1) + stats.t.ppf(POWER, n - 1))


def table(
    datasets: int = DATASETS, seed: int = SEED
) -> dict[float, dict[int, tuple[float | None, float]]]:
    """alpha -> n -> (m(n), the guard's share) for every alpha and n of the table."""
    out: dict[float, dict[int, tuple[float | None, float]]] = {}
    for alpha in ALPHAS:
        out[alpha] = {}
        for n in NS:
            check_sign_flip(n)
            out[alpha][n] = multiplier(n, alpha, datasets, seed)
            m, guard = out[alpha][n]
            print(f"alpha {alpha:g} n {n:2d}: m {m} (guard {guard:.3f})", flush=True)
    return out


def write(
    values: dict[float, dict[int, tuple[float | None, float]]], datasets: int, seed: int
) -> None:
    lines = [
        '"""The contrast\'s mde multipliers m(n): mde = m(n) x sd / sqrt(n) (iid, n < 60).',
        "",
        "Generated by `python -m calibration.contrast_mde --write`",
        f"({datasets} normal samples per n, seed {seed}); do not edit.",
        "None: no effect is detected 80% of the time (the skewness guard refuses more",
        'than 20% of symmetric samples at that n). See calibration/contrast_mde.py."""',
        "",
        "MULTIPLIERS: dict[float, dict[int, float | None]] = {",
    ]
    for alpha, row in values.items():
        lines.append(f"    {alpha!r}: {{")
        for n, (m, _) in row.items():
            lines.append(f"        {n}: {None if m is None else round(m, 4)!r},")
        lines.append("    },")
    lines.append("}")
    TABLE.write_text("\n".join(lines) + "\n", encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--datasets", type=int, default=DATASETS)
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args()
    values = table(args.datasets, args.seed)
    for alpha, row in values.items():
        for n, (m, guard) in row.items():
            formula = t_formula(n, alpha) if n >= 2 else float("nan")
            shown = "none" if m is None else f"{m:.3f}"
            print(f"alpha {alpha:g} n {n:2d}: m {shown} (t formula {formula:.3f}; guard {guard:.2f})")
    if args.write:
        write(values, args.datasets, args.seed)


if __name__ == "__main__":
    main()
