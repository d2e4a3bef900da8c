"""Group-sequential boundaries, spending functions and the betting confidence sequence.

Sources of the exact values:
- Lan-DeMets boundaries, one-sided alpha = 0.025, equally spaced looks: the R package
  gsDesign's defaults for ``gsDesign(k, test.type = 1, sfu = sfLDOF | sfLDPocock)``
  (k = 5 O'Brien-Fleming 4.8769 3.3569 2.6803 2.2898 2.0310; k = 3 3.7103 2.5114
  1.9930; k = 5 Pocock 2.4380 2.4268 2.4101 2.3966 2.3859), printed to 4 decimals.
- Jennison and Turnbull (2000), Table 2.1 (Pocock's constant C_P(K, 0.05)) and Table 2.3
  (O'Brien and Fleming's C_B(K, 0.05)), two-sided alpha = 0.05, 3 decimals.
- gsDesign's unit tests (runit.output.R, test.Deming.gsProb, from K. Anderson's 2008
  Deming lecture): repeated two-sided testing at +-1.96 has upper-crossing probability
  0.042, 0.063, 0.097, 0.124 at 2, 4, 10, 20 equally spaced looks.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import optimize, stats

from gate_service.stats.sequential import (
    Futility,
    betting_confidence_sequence,
    crossing_probabilities,
    group_sequential_boundaries,
    obrien_fleming_spending,
    open_ended_alpha,
    pocock_spending,
)


def equal(k: int) -> np.ndarray:
    return np.arange(1, k + 1) / k


@pytest.mark.parametrize(
    ("k", "spending", "expected"),
    [
        (5, "obrien_fleming", [4.8769, 3.3569, 2.6803, 2.2898, 2.0310]),
        (3, "obrien_fleming", [3.7103, 2.5114, 1.9930]),
        (5, "pocock", [2.4380, 2.4268, 2.4101, 2.3966, 2.3859]),
    ],
)
def test_lan_demets_boundaries_match_gsdesign(k, spending, expected):
    result = group_sequential_boundaries(equal(k), alpha=0.025, spending=spending)
    np.testing.assert_allclose(result.upper, expected, atol=1.5e-4)
    spend = {"obrien_fleming": obrien_fleming_spending, "pocock": pocock_spending}[spending]
    np.testing.assert_allclose(result.spent, spend(equal(k), 0.025))
    assert result.spent[-1] == pytest.approx(0.025)
    # the boundaries spend exactly what the function says
    probs = crossing_probabilities(equal(k), result.upper)
    np.testing.assert_allclose(np.cumsum(probs.upper), result.spent, rtol=1e-7, atol=1e-13)


def _two_sided(t, bounds):
    p = crossing_probabilities(t, bounds, -bounds)
    return float(p.upper.sum() + p.lower.sum())


@pytest.mark.parametrize(
    ("k", "pocock", "obf"),
    [
        (2, 2.178, 1.977),
        (3, 2.289, 2.004),
        (4, 2.361, 2.024),
        (5, 2.413, 2.040),
        (10, 2.555, 2.087),
    ],
)
def test_classical_constants_match_jennison_turnbull(k, pocock, obf):
    t = equal(k)
    c_p = optimize.brentq(lambda c: _two_sided(t, np.full(k, c)) - 0.05, 1.5, 4.0)
    c_b = optimize.brentq(lambda c: _two_sided(t, c / np.sqrt(t)) - 0.05, 1.5, 4.0)
    assert round(c_p, 3) == pocock
    assert round(c_b, 3) == obf


@pytest.mark.parametrize(("k", "expected"), [(2, 0.042), (4, 0.063), (10, 0.097), (20, 0.124)])
def test_repeated_testing_at_1_96_matches_gsdesign(k, expected):
    z = stats.norm.isf(0.025)
    p = crossing_probabilities(equal(k), np.full(k, z), np.full(k, -z))
    assert round(float(p.upper.sum()), 3) == expected


def test_unequal_looks_against_the_multivariate_normal():
    """P(no crossing) from the recursion equals the joint normal law of the Z's
    (corr(Z_i, Z_j) = sqrt(t_i / t_j)), computed by scipy's own integrator."""
    t = np.array([0.15, 0.4, 0.55, 1.0])
    result = group_sequential_boundaries(t, alpha=0.05, spending="pocock")
    corr = np.sqrt(np.minimum.outer(t, t) / np.maximum.outer(t, t))
    none = stats.multivariate_normal.cdf(
        result.upper,
        mean=np.zeros(4),
        cov=corr,
        abseps=1e-7,
        releps=1e-7,
        rng=np.random.default_rng(1),
    )
    assert 1.0 - none == pytest.approx(0.05, abs=2e-5)


def test_boundaries_against_monte_carlo():
    """Brownian paths at a fixed seed cross the O'Brien-Fleming boundaries at alpha."""
    t = equal(10)
    result = group_sequential_boundaries(t, alpha=0.025, spending="obrien_fleming")
    rng = np.random.default_rng(20261221)
    n = 400_000
    s = np.cumsum(rng.standard_normal((n, 10)) * np.sqrt(np.diff(t, prepend=0.0)), axis=1)
    crossed = np.any(s / np.sqrt(t) >= result.upper, axis=1).mean()
    se = math.sqrt(0.025 * 0.975 / n)
    assert abs(crossed - 0.025) < 4 * se


def test_futility_spends_beta_under_the_alternative():
    t = equal(4)
    fut = Futility(beta=0.2, spending="pocock")
    result = group_sequential_boundaries(t, alpha=0.025, spending="obrien_fleming", futility=fut)
    assert result.lower is not None and result.drift is not None
    assert result.drift == pytest.approx(stats.norm.isf(0.025) + stats.norm.isf(0.2))
    assert result.lower[-1] == result.upper[-1]
    assert np.all(result.lower <= result.upper)
    p = crossing_probabilities(t, result.upper, result.lower, drift=result.drift)
    # every look before the last spends exactly beta(t_k) - beta(t_{k-1})
    np.testing.assert_allclose(np.cumsum(p.lower)[:-1], pocock_spending(t, 0.2)[:-1], rtol=1e-6)
    # non-binding: the upper boundaries are those without futility
    plain = group_sequential_boundaries(t, alpha=0.025, spending="obrien_fleming")
    np.testing.assert_array_equal(result.upper, plain.upper)


def test_negligible_spending_gives_an_uncrossable_look():
    result = group_sequential_boundaries([1e-6, 1.0], alpha=0.025)
    assert math.isinf(result.upper[0]) and result.nominal[0] == 0.0
    assert result.upper[1] == pytest.approx(stats.norm.isf(0.025), abs=1e-6)


def test_open_ended_levels_sum_to_alpha():
    assert open_ended_alpha(1, 0.05) == pytest.approx(6 * 0.05 / math.pi**2)
    assert open_ended_alpha(10, 0.05) == pytest.approx(0.05 * 6 / (100 * math.pi**2))
    total = sum(open_ended_alpha(k, 0.05) for k in range(1, 200_001))
    assert total == pytest.approx(0.05, rel=1e-5) and total < 0.05


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: group_sequential_boundaries([0.5, 0.5], alpha=0.025), "increase strictly"),
        (lambda: group_sequential_boundaries([0.5, 1.2], alpha=0.025), r"lie in \(0, 1\]"),
        (lambda: group_sequential_boundaries([1.0], alpha=1.5), "alpha"),
        (lambda: group_sequential_boundaries([1.0], alpha=0.02, spending="x"), "spending"),
        (lambda: open_ended_alpha(0, 0.05), "look"),
        (lambda: betting_confidence_sequence([0.2, 1.5], alpha=0.05), "x: every"),
    ],
)
def test_errors_name_the_parameter(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_betting_capital_by_hand():
    """Two observations, hand-computed: the set excludes a mean exactly when the hedged
    capital reaches 1/alpha."""
    x = np.array([1.0, 1.0])
    alpha = 0.1
    lam1 = math.sqrt(2 * math.log(2 / alpha) / (0.25 * 1 * math.log(2)))
    mu1 = (0.5 + 1.0) / 2
    s1 = (0.25 + (1.0 - mu1) ** 2) / 2
    lam2 = math.sqrt(2 * math.log(2 / alpha) / (s1 * 2 * math.log(3)))

    def capital(m):
        plus = (1 + min(lam1, 0.5 / m) * (1 - m)) * (1 + min(lam2, 0.5 / m) * (1 - m))
        minus = (1 - min(lam1, 0.5 / (1 - m)) * (1 - m)) * (1 - min(lam2, 0.5 / (1 - m)) * (1 - m))
        return 0.5 * max(plus, minus)

    edge = optimize.brentq(lambda m: capital(m) - 1 / alpha, 1e-6, 0.9)
    cs = betting_confidence_sequence(x, alpha=alpha, grid=100_000)
    assert cs.lower[1] == pytest.approx(edge, abs=2e-5)
    assert cs.upper[1] == 1.0


def test_betting_sequence_covers_at_every_time():
    """Over 400 Bernoulli(0.3) streams of 300, a fixed seed: the sequence misses the mean
    at some time in at most alpha of them (in practice far fewer), and it narrows."""
    rng = np.random.default_rng(7)
    alpha, misses = 0.1, 0
    widths = []
    for _ in range(400):
        cs = betting_confidence_sequence(
            rng.binomial(1, 0.3, 300).astype(float), alpha=alpha, grid=500
        )
        misses += bool(np.any((cs.lower > 0.3) | (cs.upper < 0.3)))
        widths.append(cs.upper[-1] - cs.lower[-1])
    assert misses / 400 <= alpha
    assert 0.08 < float(np.mean(widths)) < 0.3
