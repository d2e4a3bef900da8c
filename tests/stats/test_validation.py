"""The shared entry-point validation: every message names its parameter."""

from __future__ import annotations

import numpy as np
import pytest

from gate_service.stats import BootstrapOptions, make_scheme, one_way_anova, weighted_mean


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda: weighted_mean([1.0, 2.0], [["a", "b"]]),
            "weights must be an array of non-negative numbers",
        ),
        (
            lambda: one_way_anova([1.0, 2.0, 3.0], np.array([1, "a", 2.5], dtype=object)),
            "groups must hold labels of one sortable type",
        ),
        (
            lambda: one_way_anova([1.0, 2.0, 3.0], [0.5, 1.5, 0.5]),
            "groups must hold integer or string labels, got dtype float64",
        ),
        (
            lambda: BootstrapOptions(rng=np.random.default_rng(0), null="zero"),  # type: ignore[arg-type]
            "null must be a finite real number, got 'zero'",
        ),
        (
            lambda: BootstrapOptions(rng=np.random.default_rng(0), level=True),
            "level must be a number strictly between 0 and 1, got True",
        ),
        (
            lambda: BootstrapOptions(rng=np.random.default_rng(0), n_boot=True),
            "n_boot must be an integer, got True",
        ),
        (lambda: make_scheme("iid", n=np.int64(1)), "n must be at least 2, got 1"),  # type: ignore[arg-type]
    ],
)
def test_validation_messages(call: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        call()  # type: ignore[operator]


def test_numpy_integers_and_labels_are_accepted() -> None:
    assert make_scheme("iid", n=np.int64(3)).n_units == 3  # type: ignore[arg-type]
    result = one_way_anova([1.0, 2.0, 3.0, 5.0], np.array(["x", "x", "y", "y"], dtype=object))
    assert result.n_groups == 2
