"""The `shared` bootstrap scheme: one multiplicity per level of two keys drawn from one set."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from gate_service.stats import (
    BootstrapOptions,
    bootstrap_correlation,
    draw_weights,
    iter_jackknife_chunks,
    make_scheme,
)


def _resample_and_duplicate(
    first: np.ndarray, second: np.ndarray, n_levels: int, n_boot: int, seed: int
) -> np.ndarray:
    """The scheme written out: draw L bodies with replacement, build every pair of draws.

    For each draw, L slots each pick a body uniformly (one `integers` call per draw,
    which consumes the generator's stream as one (B, L) call does); the resample is
    every ordered pair of slots (s, t), s == t included, for which the unit
    (body[s], body[t]) exists, and a unit's weight is how often it appears.
    """
    rng = np.random.default_rng(seed)
    unit_of = {(int(a), int(b)): i for i, (a, b) in enumerate(zip(first, second, strict=True))}
    out = np.zeros((n_boot, first.shape[0]), dtype=np.int64)
    for row in range(n_boot):
        bodies = rng.integers(0, n_levels, size=n_levels)
        for s, t in itertools.product(range(n_levels), repeat=2):
            unit = unit_of.get((int(bodies[s]), int(bodies[t])))
            if unit is not None:
                out[row, unit] += 1
    return out


def _ordered_pairs(levels: int, *, diagonal: bool) -> tuple[np.ndarray, np.ndarray]:
    pairs = [(a, b) for a in range(levels) for b in range(levels) if diagonal or a != b]
    return np.array([a for a, _ in pairs]), np.array([b for _, b in pairs])


@pytest.mark.parametrize(("levels", "diagonal"), [(4, False), (5, True), (7, False)])
def test_weights_equal_the_resample_and_duplicate_counts(levels: int, diagonal: bool) -> None:
    first, second = _ordered_pairs(levels, diagonal=diagonal)
    scheme = make_scheme("shared", [first, second])
    weights = draw_weights(scheme, n_boot=40, rng=np.random.default_rng(11))
    expected = _resample_and_duplicate(first, second, levels, 40, 11)
    np.testing.assert_array_equal(weights, expected)


def test_incomplete_design_matches_the_direct_resample() -> None:
    # five bodies, a ragged set of pairs (some bodies only ever a source or a target)
    first = np.array([0, 0, 1, 2, 3, 4, 4, 2])
    second = np.array([1, 2, 0, 3, 1, 0, 2, 2])
    weights = draw_weights(make_scheme("shared", [first, second]), n_boot=60,
                           rng=np.random.default_rng(3))
    np.testing.assert_array_equal(weights, _resample_and_duplicate(first, second, 5, 60, 3))


def test_hand_computed_draw() -> None:
    # bodies a, b, c = 0, 1, 2; units (a, b), (b, c), (c, a), (b, a)
    first, second = np.array([0, 1, 2, 1]), np.array([1, 2, 0, 0])
    scheme = make_scheme("shared", [first, second])
    rng = np.random.default_rng(0)
    picks = np.random.default_rng(0).integers(0, 3, size=(1, 3))[0]
    m = np.bincount(picks, minlength=3)
    weights = draw_weights(scheme, n_boot=1, rng=rng)[0]
    np.testing.assert_array_equal(weights, [m[0] * m[1], m[1] * m[2], m[2] * m[0], m[1] * m[0]])
    # seed 0 draws [2, 1, 1]: a absent, b twice, c once
    np.testing.assert_array_equal(picks, [2, 1, 1])
    np.testing.assert_array_equal(weights, [0, 2, 0, 0])


def test_row_sums_on_all_ordered_pairs() -> None:
    # without the diagonal, sum over a != b of m_a m_b = L^2 - sum m^2
    first, second = _ordered_pairs(6, diagonal=False)
    scheme = make_scheme("shared", [first, second])
    rng = np.random.default_rng(5)
    weights = draw_weights(scheme, n_boot=200, rng=rng)
    picks = np.random.default_rng(5).integers(0, 6, size=(200, 6))
    m = np.stack([np.bincount(row, minlength=6) for row in picks])
    np.testing.assert_array_equal(weights.sum(axis=1), 36 - (m**2).sum(axis=1))


def test_codes_share_one_space_and_levels_count_the_union() -> None:
    # arbitrary codes: 10 only a source, 30 only a target; both keys name the same 20
    first, second = np.array([10, 20, 20]), np.array([20, 30, 10])
    scheme = make_scheme("shared", [first, second])
    assert scheme.n_levels == (3, 3)
    np.testing.assert_array_equal(scheme.codes[0], [0, 1, 1])
    np.testing.assert_array_equal(scheme.codes[1], [1, 2, 0])
    assert scheme.n_jackknife == 3


def test_jackknife_leaves_a_level_out_of_both_keys() -> None:
    first, second = np.array([0, 1, 2, 1]), np.array([1, 2, 0, 0])
    rows = np.concatenate(list(iter_jackknife_chunks(make_scheme("shared", [first, second]))))
    np.testing.assert_array_equal(rows, [[0, 1, 0, 0], [0, 0, 1, 0], [1, 0, 0, 1]])


def test_same_seed_same_draws() -> None:
    first, second = _ordered_pairs(7, diagonal=False)
    scheme = make_scheme("shared", [first, second])
    a = draw_weights(scheme, n_boot=300, rng=np.random.default_rng(42))
    b = draw_weights(scheme, n_boot=300, rng=np.random.default_rng(42))
    c = draw_weights(scheme, n_boot=300, rng=np.random.default_rng(43))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_differs_from_crossed() -> None:
    # crossed draws source and target multiplicities independently; shared draws one
    first, second = _ordered_pairs(5, diagonal=False)
    shared = draw_weights(make_scheme("shared", [first, second]), n_boot=50,
                          rng=np.random.default_rng(1))
    crossed = draw_weights(make_scheme("crossed", [first, second]), n_boot=50,
                           rng=np.random.default_rng(1))
    assert not np.array_equal(shared, crossed)


def test_needs_two_levels() -> None:
    with pytest.raises(ValueError, match="at least 2 levels for scheme 'shared'"):
        make_scheme("shared", [np.array([4, 4]), np.array([4, 4])])


def test_a_null_with_body_effects_in_both_roles_holds_its_level_only_when_shared() -> None:
    # 7 bodies, their 42 ordered pairs; y and x each carry one effect per body that enters
    # as source and as target, independent of each other (a null). Pairs sharing a body
    # in either role are correlated: iid and crossed resampling ignore that (crossed draws
    # a body's source and target multiplicities independently); shared draws it once.
    first, second = _ordered_pairs(7, diagonal=False)
    schemes = {
        "iid": make_scheme("iid", n=first.shape[0]),
        "crossed": make_scheme("crossed", [first, second]),
        "shared": make_scheme("shared", [first, second]),
    }
    rejected = dict.fromkeys(schemes, 0)
    datasets = 200
    for dataset in range(datasets):
        rng = np.random.default_rng(1000 + dataset)
        u, w = rng.normal(size=7), rng.normal(size=7)
        y = u[first] + u[second] + rng.normal(size=first.shape[0])
        x = w[first] + w[second] + 0.5 * rng.normal(size=first.shape[0])
        for kind, scheme in schemes.items():
            options = BootstrapOptions(rng=np.random.default_rng(0), n_boot=400)
            ci = bootstrap_correlation(x, y, scheme, kind="pearson", options=options).ci
            rejected[kind] += bool(ci[0] > 0 or ci[1] < 0)
    rates = {kind: count / datasets for kind, count in rejected.items()}
    # measured: iid 0.44, crossed 0.16, shared 0.02 (two-sided nominal 0.05, 300 datasets)
    assert rates["shared"] <= 0.08, rates
    assert rates["crossed"] > 0.10 and rates["iid"] > 0.30, rates
