"""Bootstrap weight schemes: sums, structure, determinism, chunk invariance."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gate_service.stats import (
    draw_weights,
    iter_jackknife_chunks,
    iter_weight_chunks,
    make_scheme,
)
from gate_service.stats.weights import unit_major_chunks

FAST = settings(max_examples=50, deadline=None, database=None)
seeds = st.integers(0, 2**32 - 1)


@st.composite
def codes(draw: st.DrawFn, min_levels: int = 1, max_n: int = 30) -> np.ndarray:
    n = draw(st.integers(2, max_n))
    levels = draw(st.integers(min_levels, 6))
    values = draw(st.lists(st.integers(0, levels - 1), min_size=n, max_size=n))
    array = np.array(values) * 7 + 3  # arbitrary, not 0..L-1, codes
    if len(np.unique(array)) < min_levels:
        array[:min_levels] = np.arange(min_levels) * 7 + 3
    return array


@FAST
@given(n=st.integers(2, 40), seed=seeds, b=st.integers(1, 12))
def test_iid_rows_sum_to_n(n: int, seed: int, b: int) -> None:
    weights = draw_weights(make_scheme("iid", n=n), n_boot=b, rng=np.random.default_rng(seed))
    assert weights.shape == (b, n)
    assert weights.dtype == np.int64
    np.testing.assert_array_equal(weights.sum(axis=1), n)
    assert np.all(weights >= 0)


@FAST
@given(key=codes(), seed=seeds)
def test_stratified_keeps_every_stratum_size(key: np.ndarray, seed: int) -> None:
    weights = draw_weights(
        make_scheme("stratified", [key]), n_boot=8, rng=np.random.default_rng(seed)
    )
    for level in np.unique(key):
        members = key == level
        np.testing.assert_array_equal(weights[:, members].sum(axis=1), members.sum())
    np.testing.assert_array_equal(weights.sum(axis=1), key.shape[0])


@FAST
@given(key=codes(min_levels=2), seed=seeds)
def test_cluster_weights_are_the_level_counts(key: np.ndarray, seed: int) -> None:
    scheme = make_scheme("cluster", [key])
    weights = draw_weights(scheme, n_boot=8, rng=np.random.default_rng(seed))
    levels = np.unique(key)
    for row in weights:
        per_level = np.array([row[key == level][0] for level in levels])
        for level, count in zip(levels, per_level, strict=True):
            assert np.all(row[key == level] == count)  # constant within a cluster
        assert per_level.sum() == len(levels)  # a multinomial over the L levels


@FAST
@given(first=codes(min_levels=2), seed=seeds, data=st.data())
def test_crossed_weights_factorise(first: np.ndarray, seed: int, data: st.DataObject) -> None:
    n = first.shape[0]
    second = np.array(data.draw(st.lists(st.integers(0, 4), min_size=n, max_size=n)))
    second[:2] = [0, 1]
    scheme = make_scheme("crossed", [first, second])
    weights = draw_weights(scheme, n_boot=8, rng=np.random.default_rng(seed))
    _, k1 = np.unique(first, return_inverse=True)
    _, k2 = np.unique(second, return_inverse=True)
    l1, l2 = k1.max() + 1, k2.max() + 1
    # the documented draw: one pick per level slot of each key, counted per key
    picks = np.random.default_rng(seed).integers(0, np.array([l1] * l1 + [l2] * l2), (8, l1 + l2))
    for row, pick in zip(weights, picks, strict=True):
        a = np.bincount(pick[:l1], minlength=l1)
        b = np.bincount(pick[l1:], minlength=l2)
        assert a.sum() == l1 and b.sum() == l2
        np.testing.assert_array_equal(row, a[k1] * b[k2])


@FAST
@given(rows=st.integers(2, 6), columns=st.integers(2, 6), seed=seeds)
def test_crossed_weights_are_rank_one_on_a_grid(rows: int, columns: int, seed: int) -> None:
    first = np.repeat(np.arange(rows), columns)
    second = np.tile(np.arange(columns), rows)
    weights = draw_weights(
        make_scheme("crossed", [first, second]), n_boot=6, rng=np.random.default_rng(seed)
    )
    for row in weights:
        grid = row.reshape(rows, columns)
        assert np.linalg.matrix_rank(grid) <= 1
        assert grid.sum() == rows * columns


def test_crossed_on_a_complete_grid_sums_to_n_and_matches_the_draws() -> None:
    source = np.repeat(np.arange(4), 3)
    target = np.tile(np.arange(3), 4)
    scheme = make_scheme("crossed", [source, target])
    weights = draw_weights(scheme, n_boot=50, rng=np.random.default_rng(3))
    np.testing.assert_array_equal(weights.sum(axis=1), 12)  # (sum a)(sum b) = 4 * 3
    # the draws are picks of the 4 + 3 slots, one integers() call per chunk
    picks = np.random.default_rng(3).integers(0, np.array([4] * 4 + [3] * 3), size=(50, 7))
    for row, pick in zip(weights, picks, strict=True):
        a = np.bincount(pick[:4], minlength=4)
        b = np.bincount(pick[4:], minlength=3)
        np.testing.assert_array_equal(row, a[source] * b[target])


def test_iid_draws_are_scipy_bootstrap_index_draws() -> None:
    # scipy.stats.bootstrap(paired=True) resamples indices rng.integers(0, n, (B, n))
    n, b = 9, 40
    weights = draw_weights(make_scheme("iid", n=n), n_boot=b, rng=np.random.default_rng(11))
    indices = np.random.default_rng(11).integers(0, n, (b, n))
    expected = np.array([np.bincount(row, minlength=n) for row in indices])
    np.testing.assert_array_equal(weights, expected)


@pytest.mark.parametrize("kind", ["iid", "cluster", "crossed", "stratified"])
def test_chunk_size_does_not_change_the_draws(kind: str) -> None:
    rng = np.random.default_rng(0)
    first = rng.integers(0, 5, 30)
    first[:5] = np.arange(5)
    second = rng.integers(0, 4, 30)
    second[:4] = np.arange(4)
    keys = {"iid": [], "cluster": [first], "crossed": [first, second], "stratified": [first]}[kind]
    scheme = make_scheme(kind, keys, n=30)
    reference = np.concatenate(
        list(iter_weight_chunks(scheme, n_boot=103, rng=np.random.default_rng(5), chunk_size=103))
    )
    for chunk_size in (1, 7, 50, 1000):
        chunks = list(
            iter_weight_chunks(
                scheme, n_boot=103, rng=np.random.default_rng(5), chunk_size=chunk_size
            )
        )
        assert all(chunk.shape[0] <= chunk_size for chunk in chunks)
        np.testing.assert_array_equal(np.concatenate(chunks), reference)
    np.testing.assert_array_equal(
        draw_weights(scheme, n_boot=103, rng=np.random.default_rng(5)), reference
    )


@FAST
@given(seed=seeds)
def test_same_seed_same_draws_other_seed_other_draws(seed: int) -> None:
    scheme = make_scheme("iid", n=25)
    first = draw_weights(scheme, n_boot=20, rng=np.random.default_rng(seed))
    again = draw_weights(scheme, n_boot=20, rng=np.random.default_rng(seed))
    other = draw_weights(scheme, n_boot=20, rng=np.random.default_rng(seed + 1))
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other)


def test_stratum_of_one_unit_keeps_weight_one() -> None:
    key = np.array([0, 1, 1, 1, 2, 2])
    weights = draw_weights(
        make_scheme("stratified", [key]), n_boot=30, rng=np.random.default_rng(1)
    )
    np.testing.assert_array_equal(weights[:, 0], 1)


def test_scheme_records_levels_and_jackknife_size() -> None:
    key = np.array([5, 5, 9, 9, 9, 2])
    other = np.array([0, 1, 0, 1, 0, 1])
    assert make_scheme("iid", n=6).n_jackknife == 6
    cluster = make_scheme("cluster", [key])
    assert cluster.n_levels == (3,)
    assert cluster.n_jackknife == 3
    np.testing.assert_array_equal(cluster.codes[0], [1, 1, 2, 2, 2, 0])
    crossed = make_scheme("crossed", [key, other])
    assert crossed.n_levels == (3, 2)
    assert crossed.n_jackknife == 5
    assert make_scheme("stratified", [key]).n_jackknife == 6


def test_jackknife_rows_leave_out_units_clusters_and_levels() -> None:
    key = np.array([5, 5, 9, 9, 9, 2])
    other = np.array([0, 1, 0, 1, 0, 1])
    iid = np.concatenate(list(iter_jackknife_chunks(make_scheme("iid", n=4), chunk_size=3)))
    np.testing.assert_array_equal(iid, 1 - np.eye(4, dtype=np.int64))
    cluster = np.concatenate(list(iter_jackknife_chunks(make_scheme("cluster", [key]))))
    np.testing.assert_array_equal(
        cluster, [[1, 1, 1, 1, 1, 0], [0, 0, 1, 1, 1, 1], [1, 1, 0, 0, 0, 1]]
    )
    crossed = np.concatenate(
        list(iter_jackknife_chunks(make_scheme("crossed", [key, other]), chunk_size=2))
    )
    np.testing.assert_array_equal(
        crossed,
        [
            [1, 1, 1, 1, 1, 0],
            [0, 0, 1, 1, 1, 1],
            [1, 1, 0, 0, 0, 1],
            [0, 1, 0, 1, 0, 1],
            [1, 0, 1, 0, 1, 0],
        ],
    )


@pytest.mark.parametrize(
    ("kind", "keys", "n", "message"),
    [
        ("bootstrap", [], 5, "kind must be one of"),
        ("iid", [], None, "n is required for scheme 'iid'"),
        ("iid", [], 1, "n must be at least 2"),
        ("iid", [[0, 1]], None, r"keys must hold 0 code array\(s\) for scheme 'iid', got 1"),
        ("cluster", [], None, r"keys must hold 1 code array\(s\) for scheme 'cluster', got 0"),
        ("crossed", [[0, 1]], None, r"keys must hold 2 code array\(s\)"),
        ("cluster", [[0, 0, 0]], None, "keys\\[0\\] must have at least 2 levels"),
        ("crossed", [[0, 1, 1], [2, 2, 2]], None, "keys\\[1\\] must have at least 2 levels"),
        ("cluster", [[0.5, 1.0]], None, "keys\\[0\\] must be integer level codes"),
        ("cluster", [[[0, 1]]], None, "keys\\[0\\] must be one-dimensional"),
        ("crossed", [[0, 1, 1], [0, 1]], None, "keys\\[1\\] must have length 3, got 2"),
        ("cluster", [[0, 1, 1]], 4, "keys\\[0\\] must have length 4, got 3"),
        ("stratified", [[]], None, "keys\\[0\\] must not be empty"),
        ("stratified", [[4]], None, "the scheme needs at least 2 units, got 1"),
        ("cluster", "ab", None, "keys must be a sequence of integer code arrays"),
    ],
)
def test_make_scheme_errors(kind: str, keys: object, n: int | None, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make_scheme(kind, keys, n=n)  # type: ignore[arg-type]


def test_iterator_argument_errors() -> None:
    scheme = make_scheme("iid", n=5)
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="n_boot must be at least 1, got 0"):
        iter_weight_chunks(scheme, n_boot=0, rng=rng)
    with pytest.raises(ValueError, match="n_boot must be an integer"):
        iter_weight_chunks(scheme, n_boot=2.5, rng=rng)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="rng must be a numpy.random.Generator, got RandomState"):
        iter_weight_chunks(scheme, n_boot=5, rng=np.random.RandomState(0))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="chunk_size must be at least 1, got 0"):
        iter_weight_chunks(scheme, n_boot=5, rng=rng, chunk_size=0)
    with pytest.raises(ValueError, match="scheme must be a ResamplingScheme from make_scheme"):
        iter_weight_chunks("iid", n_boot=5, rng=rng)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="scheme must be a ResamplingScheme"):
        iter_jackknife_chunks(None)  # type: ignore[arg-type]


@pytest.mark.parametrize("kind", ["iid", "cluster", "crossed", "stratified", "shared"])
def test_unit_major_draws_are_the_chunks_transposed_in_the_given_row_order(kind: str) -> None:
    # the Spearman fast path counts straight into (n, b) in its own row order;
    # it must be the public draws, draw for draw, for every scheme
    rng = np.random.default_rng(0)
    first = rng.integers(0, 5, 30)
    first[:5] = np.arange(5)
    second = rng.integers(0, 4, 30)
    second[:4] = np.arange(4)
    keys = {
        "iid": [],
        "cluster": [first],
        "crossed": [first, second],
        "stratified": [first],
        "shared": [first, second],
    }[kind]
    scheme = make_scheme(kind, keys, n=30)
    unit_order = rng.permutation(30).astype(np.int64)
    reference = draw_weights(scheme, n_boot=103, rng=np.random.default_rng(5))
    for chunk_size in (1, 7, 103, 500):
        chunks = [
            chunk.copy()  # each chunk reuses one buffer
            for chunk in unit_major_chunks(
                scheme, 103, np.random.default_rng(5), chunk_size, unit_order
            )
        ]
        assert all(chunk.dtype == np.float64 and chunk.shape[0] == 30 for chunk in chunks)
        np.testing.assert_array_equal(np.concatenate(chunks, axis=1), reference[:, unit_order].T)
