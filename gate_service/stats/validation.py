"""Input validation shared by the public entry points of the statistics core.

Every public function validates its inputs once, at entry, with these
helpers; each message names the offending parameter so a caller (or a 422
handler) can say what was wrong.
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


def as_float_vector(
    value: ArrayLike, name: str, *, n: int | None = None, min_size: int = 1
) -> FloatArray:
    """Return `value` as a finite float64 array of shape (n,)."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be an array of real numbers") from error
    if array.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {array.shape}")
    if n is not None and array.shape[0] != n:
        raise ValueError(f"{name} must have length {n}, got {array.shape[0]}")
    if array.shape[0] == 0:
        raise ValueError(f"{name} must not be empty")
    if array.shape[0] < min_size:
        raise ValueError(f"{name} must have at least {min_size} values, got {array.shape[0]}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must contain only finite values")
    return array


def as_level_codes(value: ArrayLike, name: str, *, n: int | None = None) -> IntArray:
    """Return integer level codes of shape (n,), relabelled to 0..L-1 in sorted order."""
    array = np.asarray(value)
    if array.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {array.shape}")
    if array.shape[0] == 0:
        raise ValueError(f"{name} must not be empty")
    if array.dtype.kind not in "iub":
        raise ValueError(f"{name} must be integer level codes, got dtype {array.dtype}")
    if n is not None and array.shape[0] != n:
        raise ValueError(f"{name} must have length {n}, got {array.shape[0]}")
    _, codes = np.unique(array, return_inverse=True)
    return codes.astype(np.int64).reshape(-1)


def as_group_labels(value: ArrayLike, name: str, *, n: int) -> tuple[IntArray, tuple[Any, ...]]:
    """Return (codes 0..G-1 of shape (n,), the G distinct labels in sorted order)."""
    array = np.asarray(value)
    if array.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {array.shape}")
    if array.shape[0] != n:
        raise ValueError(f"{name} must have length {n}, got {array.shape[0]}")
    if array.dtype.kind not in "iubUO":
        raise ValueError(f"{name} must hold integer or string labels, got dtype {array.dtype}")
    try:
        labels, codes = np.unique(array, return_inverse=True)
    except TypeError as error:
        raise ValueError(f"{name} must hold labels of one sortable type") from error
    return codes.astype(np.int64).reshape(-1), tuple(
        label.item() if isinstance(label, np.generic) else label for label in labels
    )


def as_trials(trials: ArrayLike | float, n: int) -> FloatArray:
    """Trials per unit, (n,) positive, from an array of shape (n,) or one common number."""
    if np.ndim(trials) == 0:
        try:
            common = float(trials)  # type: ignore[arg-type]
        except (TypeError, ValueError) as error:
            raise ValueError("trials must be a positive number or an array of them") from error
        m = as_float_vector(np.full(n, common), "trials")
    else:
        m = as_float_vector(trials, "trials", n=n)
    if np.any(m <= 0):
        raise ValueError("trials must be positive")
    return m


def as_weight_matrix(value: ArrayLike, name: str, *, n: int) -> FloatArray:
    """Return non-negative finite weights as float64 of shape (b, n); (n,) becomes (1, n)."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be an array of non-negative numbers") from error
    if array.ndim == 1:
        array = array[np.newaxis, :]
    if array.ndim != 2:
        raise ValueError(f"{name} must have shape (b, n), got shape {array.shape}")
    if array.shape[1] != n:
        raise ValueError(f"{name} must have {n} columns (one per unit), got {array.shape[1]}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must contain only finite values")
    if np.any(array < 0):
        raise ValueError(f"{name} must be non-negative")
    return array


def check_generator(rng: object, name: str = "rng") -> np.random.Generator:
    """Require a numpy Generator (never the global random state)."""
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"{name} must be a numpy.random.Generator, got {type(rng).__name__}")
    return rng


def check_int(value: object, name: str, *, minimum: int) -> int:
    """Require an integer (not bool) of at least `minimum`."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if int(value) < minimum:
        raise ValueError(f"{name} must be at least {minimum}, got {value}")
    return int(value)


def check_probability(value: object, name: str) -> float:
    """Require a real number strictly between 0 and 1."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise ValueError(f"{name} must be a number strictly between 0 and 1, got {value!r}")
    number = float(value)
    if not 0.0 < number < 1.0:
        raise ValueError(f"{name} must be strictly between 0 and 1, got {value}")
    return number


def check_real(value: object, name: str) -> float:
    """Require a finite real number."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise ValueError(f"{name} must be a finite real number, got {value!r}")
    number = float(value)
    if not np.isfinite(number):
        raise ValueError(f"{name} must be a finite real number, got {value}")
    return number


def check_choice(value: object, name: str, choices: Collection[str]) -> str:
    """Require one of a fixed set of strings."""
    if not isinstance(value, str) or value not in choices:
        options = ", ".join(repr(choice) for choice in choices)
        raise ValueError(f"{name} must be one of {options}, got {value!r}")
    return value


def read_only(array: np.ndarray) -> np.ndarray:
    """Mark an array stored in a frozen result as read-only, and return it."""
    array.setflags(write=False)
    return array
