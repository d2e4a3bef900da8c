"""Bootstrap draws as integer weight matrices over independent units.

A bootstrap draw is a weight vector of shape (n,): unit i enters the
resample w[i] times. B draws form a (B, n) matrix, produced here in chunks
of rows so that memory stays bounded for any B.

Every scheme is built from "slots": one draw picks, for each slot, a
category uniformly at random, and a category's count is how many slots
picked it. Counting n uniform picks among n categories is exactly a
multinomial(n, 1/n) draw. Schemes and the row sums of their weights:

- ``iid``: n slots over the n units; w = counts. Row sum: n.
- ``cluster`` (one key, L levels): L slots over the L levels; a unit's
  weight is its level's count. Row sum: sum over levels of count x level
  size, which is n when all clusters have equal size and random otherwise.
- ``crossed`` (two keys, L1 and L2 levels; Owen's pigeonhole bootstrap):
  independent multinomials over each key's levels, a[k1] and b[k2]; a unit's
  weight is a[k1] * b[k2]. Row sum: sum over units of a[k1] * b[k2]; it is
  L1 * L2 (= n) for a complete grid with one unit per cell, random for an
  incomplete or replicated one, and may be 0 (then weighted statistics of
  that draw are NaN).
- ``stratified`` (one key): a multinomial within each level of the key, so
  each stratum keeps its size. Row sum: n.
- ``shared`` (two keys whose levels come from one set, e.g. source and target
  of ordered pairs of morphologies): one multinomial over the L levels of the
  union, m[l], shared by both keys (a body drawn twice counts twice as source
  and twice as target); a unit's weight is m[k1] * m[k2]. Row sum: random;
  for all L(L - 1) ordered pairs without the diagonal it is
  L^2 - sum_l m[l]^2, and 0 when one level takes all L draws (then weighted
  statistics of that draw are NaN).

Draw order (why the chunk size never changes the draws): each chunk of b
draws is one call ``rng.integers(0, high, size=(b, T))`` over the T slots
of the scheme, consumed row by row. Numpy's bounded integers consume the
bit stream sequentially, so chunks of any size concatenate to the same
(B, T) array, and the same seed gives the same weights for every chunk size.
For ``iid`` this is also exactly the index matrix that
``scipy.stats.bootstrap(..., paired=True)`` draws from the same seed.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from .validation import (
    FloatArray,
    IntArray,
    as_level_codes,
    check_choice,
    check_generator,
    check_int,
    read_only,
)

SchemeKind = Literal["iid", "cluster", "crossed", "stratified", "shared"]
SCHEME_KINDS: tuple[str, ...] = ("iid", "cluster", "crossed", "stratified", "shared")
MAX_CHUNK_ROWS = 1000
CHUNK_ELEMENTS = 1_000_000
# the rank statistics' chunks: three float64 (n, b) arrays at once stay near
# the 4 MB of L2 cache per core (their values never depend on the chunk size)
RANK_CHUNK_ELEMENTS = 400_000
RANK_MIN_CHUNK_ROWS = 256
_KEY_COUNT = {"iid": 0, "cluster": 1, "crossed": 2, "stratified": 1, "shared": 2}


@dataclass(frozen=True, eq=False)
class ResamplingScheme:
    """A validated bootstrap scheme over n units (build it with `make_scheme`).

    Attributes:
        kind: "iid" | "cluster" | "crossed" | "stratified" | "shared".
        n_units: n, the number of independent units.
        codes: one array of shape (n,) per key, level codes relabelled 0..L-1
            in sorted order of the original codes (for shared: of the union
            of both keys' codes, so equal codes name the same level).
        n_levels: L per key (() for iid; for shared, L of the union twice).
        n_jackknife: number of leave-one-out rows used by BCa: n for iid and
            stratified (units), L for cluster (clusters), L1 + L2 for crossed
            (each level of either key left out in turn), L for shared (each
            level left out of both keys at once).
    """

    kind: SchemeKind
    n_units: int
    codes: tuple[IntArray, ...]
    n_levels: tuple[int, ...]
    n_jackknife: int
    # Slot layout: the upper bound and category offset of each of the T slots.
    _slot_high: IntArray | int = field(repr=False)
    _slot_offset: IntArray | None = field(repr=False)
    _n_categories: int = field(repr=False)
    # Stratified: column of `counts` that holds each unit's weight, shape (n,).
    _unit_column: IntArray | None = field(repr=False)
    # Jackknife row j drops every unit whose membership code equals j; shape (m, n).
    _membership: IntArray = field(repr=False)


def make_scheme(
    kind: str, keys: Sequence[ArrayLike] = (), *, n: int | None = None
) -> ResamplingScheme:
    """Validate a scheme spec and precompute its slot layout.

    Args:
        kind: "iid" | "cluster" | "crossed" | "stratified" | "shared".
        keys: level codes, one integer array of shape (n,) per key: none for
            iid, one for cluster and stratified, two for crossed and shared
            (for shared, both in one code space: code c names the same level
            in either key).
        n: number of units; required for iid, checked against the keys otherwise.

    Returns:
        A frozen `ResamplingScheme`.
    """
    checked_kind = check_choice(kind, "kind", SCHEME_KINDS)
    if isinstance(keys, str | bytes) or not isinstance(keys, Sequence):
        raise ValueError("keys must be a sequence of integer code arrays")
    expected = _KEY_COUNT[checked_kind]
    if len(keys) != expected:
        raise ValueError(
            f"keys must hold {expected} code array(s) for scheme {checked_kind!r}, got {len(keys)}"
        )
    n_units = None if n is None else check_int(n, "n", minimum=2)
    codes: list[IntArray] = []
    for index, key in enumerate(keys):
        key_codes = as_level_codes(key, f"keys[{index}]", n=n_units)
        n_units = key_codes.shape[0]
        codes.append(read_only(key_codes))
    if checked_kind == "shared":
        codes = _joint_codes(keys)
    if n_units is None:
        raise ValueError("n is required for scheme 'iid'")
    if n_units < 2:
        raise ValueError(f"the scheme needs at least 2 units, got {n_units}")
    n_levels = tuple(int(key_codes.max()) + 1 for key_codes in codes)
    if checked_kind == "shared":
        joint_levels = max(n_levels)
        n_levels = (joint_levels, joint_levels)
    if checked_kind in ("cluster", "crossed", "shared"):
        for index, levels in enumerate(n_levels):
            if levels < 2:
                raise ValueError(
                    f"keys[{index}] must have at least 2 levels for scheme {checked_kind!r}, "
                    f"got {levels}"
                )
    return _build(checked_kind, n_units, tuple(codes), n_levels)


def _joint_codes(keys: Sequence[ArrayLike]) -> list[IntArray]:
    """Both keys relabelled 0..L-1 over the sorted union of their (validated) codes."""
    first, second = (np.asarray(key).astype(np.int64) for key in keys)
    _, joint = np.unique(np.concatenate([first, second]), return_inverse=True)
    joint = joint.astype(np.int64).reshape(-1)
    n = first.shape[0]
    return [read_only(joint[:n].copy()), read_only(joint[n:].copy())]


def _build(
    kind: str, n: int, codes: tuple[IntArray, ...], n_levels: tuple[int, ...]
) -> ResamplingScheme:
    slot_high: IntArray | int
    slot_offset: IntArray | None = None
    unit_column: IntArray | None = None
    if kind == "iid":
        slot_high, n_categories = n, n
        membership = np.arange(n, dtype=np.int64)[np.newaxis, :]
    elif kind == "cluster":
        slot_high, n_categories = n_levels[0], n_levels[0]
        membership = codes[0][np.newaxis, :]
    elif kind == "crossed":
        first, second = n_levels
        slot_high = np.repeat(np.array([first, second], dtype=np.int64), [first, second])
        slot_offset = np.repeat(np.array([0, first], dtype=np.int64), [first, second])
        n_categories = first + second
        membership = np.stack([codes[0], codes[1] + first])
    elif kind == "shared":
        slot_high, n_categories = n_levels[0], n_levels[0]
        membership = np.stack([codes[0], codes[1]])
    else:  # stratified: slots are the units sorted by stratum
        order = np.argsort(codes[0], kind="stable")
        sizes = np.bincount(codes[0], minlength=n_levels[0])
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        stratum_of_slot = codes[0][order]
        slot_high = sizes[stratum_of_slot].astype(np.int64)
        slot_offset = starts[stratum_of_slot].astype(np.int64)
        n_categories = n
        unit_column = np.empty(n, dtype=np.int64)
        unit_column[order] = np.arange(n, dtype=np.int64)
        membership = np.arange(n, dtype=np.int64)[np.newaxis, :]
    n_jackknife = int(membership.max()) + 1
    return ResamplingScheme(
        kind=kind,  # type: ignore[arg-type]
        n_units=n,
        codes=codes,
        n_levels=n_levels,
        n_jackknife=n_jackknife,
        _slot_high=slot_high,
        _slot_offset=slot_offset,
        _n_categories=n_categories,
        _unit_column=unit_column,
        _membership=membership,
    )


def _draw_chunk(scheme: ResamplingScheme, b: int, rng: np.random.Generator) -> IntArray:
    """One chunk of b draws, int64 of shape (b, n), C-contiguous."""
    high = scheme._slot_high
    n_slots = high if isinstance(high, int) else high.shape[0]
    picks = rng.integers(0, high, size=(b, n_slots))
    n_categories = scheme._n_categories
    # count category c of draw r at r * C + c, i.e. a (b, C) table of counts
    offsets = np.arange(b, dtype=np.int64)[:, np.newaxis] * n_categories
    if scheme._slot_offset is not None:
        offsets = offsets + scheme._slot_offset
    picks += offsets
    counts = np.bincount(picks.ravel(), minlength=b * n_categories).reshape(b, n_categories)
    if scheme.kind == "iid":
        return counts
    if scheme.kind == "cluster":
        return np.take(counts, scheme.codes[0], axis=1)
    if scheme.kind == "crossed":
        weights = np.take(counts, scheme.codes[0], axis=1)
        weights *= np.take(counts, scheme.codes[1] + scheme.n_levels[0], axis=1)
        return weights
    if scheme.kind == "shared":
        weights = np.take(counts, scheme.codes[0], axis=1)
        weights *= np.take(counts, scheme.codes[1], axis=1)
        return weights
    assert scheme._unit_column is not None
    return np.take(counts, scheme._unit_column, axis=1)


def unit_major_chunks(
    scheme: ResamplingScheme,
    n_boot: int,
    rng: np.random.Generator,
    chunk_size: int,
    unit_order: IntArray,
) -> Iterator[FloatArray]:
    """The draws of `weight_chunks`, transposed: float64 (n, b) with row k = unit unit_order[k].

    The same generator calls in the same order, so the same seed gives the
    same weights as `weight_chunks` (chunk j here is chunk j there, taken
    as ``chunk[:, unit_order].T``). Counting with the category as the major
    index gives the unit-major layout without a transposing copy. Each
    yielded array is overwritten by the next: one buffer serves all chunks.
    """
    high = scheme._slot_high
    n_slots = high if isinstance(high, int) else high.shape[0]
    n_categories = scheme._n_categories
    buffer = np.empty(scheme.n_units * min(chunk_size, n_boot), dtype=np.float64)
    index = np.empty(min(chunk_size, n_boot) * n_slots, dtype=np.int64)
    # count category c of draw r at c * b + r, i.e. a (C, b) table of counts;
    # for iid the category is the unit, so its row is folded into that index
    row_of_unit = np.empty(scheme.n_units, dtype=np.int64)
    row_of_unit[unit_order] = np.arange(scheme.n_units, dtype=np.int64)
    for start in range(0, n_boot, chunk_size):
        b = min(chunk_size, n_boot - start)
        picks = rng.integers(0, high, size=(b, n_slots))
        flat = index[: b * n_slots].reshape(b, n_slots)
        if scheme.kind == "iid":
            np.take(row_of_unit * b, picks, out=flat, mode="clip")
        else:
            if scheme._slot_offset is not None:
                picks += scheme._slot_offset
            np.multiply(picks, b, out=flat)
        flat += np.arange(b, dtype=np.int64)[:, np.newaxis]
        counts = np.bincount(flat.ravel(), minlength=n_categories * b).reshape(n_categories, b)
        weights = buffer[: scheme.n_units * b].reshape(scheme.n_units, b)
        if scheme.kind == "iid":
            np.copyto(weights, counts)
        elif scheme.kind == "cluster":
            np.copyto(weights, np.take(counts, scheme.codes[0][unit_order], axis=0))
        elif scheme.kind in ("crossed", "shared"):
            second = scheme.codes[1][unit_order]
            if scheme.kind == "crossed":
                second = second + scheme.n_levels[0]
            np.multiply(
                np.take(counts, scheme.codes[0][unit_order], axis=0),
                np.take(counts, second, axis=0),
                out=weights,
            )
        else:
            assert scheme._unit_column is not None
            np.copyto(weights, np.take(counts, scheme._unit_column[unit_order], axis=0))
        yield weights


def iter_weight_chunks(
    scheme: ResamplingScheme,
    *,
    n_boot: int,
    rng: np.random.Generator,
    chunk_size: int | None = None,
) -> Iterator[IntArray]:
    """Yield the B = n_boot bootstrap draws in chunks.

    Args:
        scheme: from `make_scheme`.
        n_boot: B, the number of draws.
        rng: the only source of randomness; advanced by the draws.
        chunk_size: rows per chunk (memory is O(chunk_size x n)); None for
            the default of `chunk_rows`.

    Yields:
        int64 weight chunks of shape (b, n), b <= chunk_size, in draw order;
        the chunks concatenate to the same (B, n) matrix for any chunk_size.
    """
    check_scheme(scheme)
    n_boot = check_int(n_boot, "n_boot", minimum=1)
    check_generator(rng)
    return weight_chunks(scheme, n_boot, rng, chunk_rows(chunk_size, scheme.n_units))


def weight_chunks(
    scheme: ResamplingScheme, n_boot: int, rng: np.random.Generator, chunk_size: int
) -> Iterator[IntArray]:
    """`iter_weight_chunks` with its arguments already checked (`check_scheme`, a
    positive `n_boot` and `chunk_size`)."""
    for start in range(0, n_boot, chunk_size):
        yield _draw_chunk(scheme, min(chunk_size, n_boot - start), rng)


def draw_weights(scheme: ResamplingScheme, *, n_boot: int, rng: np.random.Generator) -> IntArray:
    """All B draws at once, int64 of shape (B, n): a convenience for small B.

    Identical to concatenating `iter_weight_chunks` for the same seed.
    """
    return np.concatenate(list(iter_weight_chunks(scheme, n_boot=n_boot, rng=rng)), axis=0)


def iter_jackknife_chunks(
    scheme: ResamplingScheme, *, chunk_size: int | None = None
) -> Iterator[IntArray]:
    """Yield the leave-one-out weights that BCa's acceleration uses.

    Row j (of scheme.n_jackknife) is all ones except zeros on the units left
    out: unit j (iid, stratified), cluster j (cluster), level j of the
    first key then level j - L1 of the second key (crossed), or every unit
    with level j in either key (shared).

    Yields:
        int64 chunks of shape (b, n), b <= chunk_size.
    """
    check_scheme(scheme)
    return jackknife_chunks(scheme, chunk_rows(chunk_size, scheme.n_units))


def jackknife_chunks(scheme: ResamplingScheme, chunk_size: int) -> Iterator[IntArray]:
    """`iter_jackknife_chunks` with its arguments already checked."""
    membership = scheme._membership
    for start in range(0, scheme.n_jackknife, chunk_size):
        rows = np.arange(start, min(start + chunk_size, scheme.n_jackknife), dtype=np.int64)
        left_out = np.zeros((rows.shape[0], scheme.n_units), dtype=bool)
        for member in membership:
            left_out |= member[np.newaxis, :] == rows[:, np.newaxis]
        yield (~left_out).astype(np.int64)


def chunk_rows(chunk_size: int | None, n_units: int, *, rank: bool = False) -> int:
    """Rows per chunk: `chunk_size`, or by default min(1000, max(64, 1e6 // n)).

    The default keeps one float64 chunk near 8 MB (cache-friendly; larger
    chunks measured slower) while leaving enough rows to vectorise over.
    With ``rank=True`` (the Spearman path, whose values are exact for any
    chunk size) the default is min(1000, max(256, 4e5 // n)): smaller
    chunks keep its working arrays in cache, and 256 rows keep its loops
    over units vectorised.
    """
    if chunk_size is None:
        if rank:
            return min(MAX_CHUNK_ROWS, max(RANK_MIN_CHUNK_ROWS, RANK_CHUNK_ELEMENTS // n_units))
        return min(MAX_CHUNK_ROWS, max(64, CHUNK_ELEMENTS // n_units))
    return check_int(chunk_size, "chunk_size", minimum=1)


def check_scheme(scheme: object) -> None:
    """Refuse anything but a `ResamplingScheme` (ValueError naming ``scheme``)."""
    if not isinstance(scheme, ResamplingScheme):
        raise ValueError(
            f"scheme must be a ResamplingScheme from make_scheme, got {type(scheme).__name__}"
        )
