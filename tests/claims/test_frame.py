"""Frames: where filtering, re-collapsing to the claim's unit, seeds as units."""

from __future__ import annotations

import numpy as np
import pytest

from gate_service.claims import ClaimRefused, evaluate_claim, needs_rows
from gate_service.claims.frame import build_frame, normalise
from schemas import ExperimentSpec
from tests.claims.datasets import claim, from_rows

ARMS = ExperimentSpec.model_validate(
    {
        "name": "arms.v1",
        "unit_keys": ["arm", "k"],
        "replicate_key": "seed",
        "measures": {
            "success": {"type": "proportion", "trials": "n_eval"},
            "n_eval": {"type": "count"},
            "score": {"type": "real"},
        },
        "covariates": {"heavy": "bool", "mass": "real"},
    }
)


def _data():
    rows = []
    for arm, heavy, mass in (("a", True, 2.0), ("b", False, 1.0)):
        for k in ("1", "6"):
            for seed in range(2):
                trials = 10 if seed == 0 else 30
                success = 0.5 if seed == 0 else 0.1
                score = float(seed) + (1.0 if k == "6" else 0.0)
                rows.append(
                    (
                        {"arm": arm, "k": k},
                        seed,
                        {"success": success, "n_eval": trials, "score": score},
                        {"heavy": heavy, "mass": mass},
                    )
                )
    return from_rows(ARMS, rows)


def _spec(**fields):
    return claim(
        kind="variance_components",
        experiment="arms.v1",
        outcome="score",
        factors=["arm", "k"],
        **fields,
    )


def test_normalise_matches_numbers_and_text() -> None:
    assert normalise(6) == normalise("6") == normalise(6.0) == "6"
    assert normalise(1.5) == normalise("1.5")
    assert normalise(True) == "true"
    assert normalise("arm") == "arm"


def test_default_frame_is_the_collapsed_table() -> None:
    frame = build_frame(_spec(), _data())
    assert frame.n == 4 and frame.total_rows == 8
    # pooled proportion: (0.5 * 10 + 0.1 * 30) / 40; trials summed; real measure averaged
    assert frame.measures["success"] == pytest.approx([0.2] * 4)
    assert frame.measures["n_eval"].tolist() == [40.0] * 4
    assert frame.measures["score"].tolist() == [0.5, 1.5, 0.5, 1.5]


def test_where_filters_on_keys_and_covariates_with_numbers() -> None:
    assert build_frame(_spec(where={"k": 6}), _data()).n == 2
    assert build_frame(_spec(where={"k": [1, 6], "heavy": True}), _data()).n == 2
    assert build_frame(_spec(where={"mass": 1}), _data()).keys("arm") == ["b", "b"]


def test_unit_subset_recollapses_by_mean_and_pooling() -> None:
    spec = claim(
        kind="contrast",
        experiment="arms.v1",
        measures=["success", "score"],
        unit=["arm"],
        unit_exception="arms as units",
    )
    frame = build_frame(spec, _data())
    assert frame.n == 2 and frame.n_rows.tolist() == [4, 4]
    assert frame.measures["score"].tolist() == [1.0, 1.0]
    assert frame.measures["n_eval"].tolist() == [80.0, 80.0]
    assert frame.measures["success"] == pytest.approx([0.2, 0.2])
    assert frame.values("heavy") == [True, False]  # constant within the new unit
    with pytest.raises(ClaimRefused, match="k"):
        frame.values("k")  # varies within an arm


def test_seeds_as_units_come_from_raw_rows() -> None:
    spec = claim(
        kind="contrast",
        experiment="arms.v1",
        measures=["success", "score"],
        unit=["seed"],
        unit_exception="seeds on a fixed suite",
    )
    assert needs_rows(spec) and needs_rows(spec, ARMS)
    frame = build_frame(spec, _data())
    assert frame.n == 2 and frame.total_rows == 8
    assert frame.keys("seed") == ["0", "1"]
    assert frame.measures["score"].tolist() == [0.5, 1.5]
    assert frame.measures["success"] == pytest.approx([0.5, 0.1])
    evaluation = evaluate_claim(spec, _data())
    assert (evaluation.n_units, evaluation.n_rows) == (2, 8)
    assert evaluation.unit == ("seed",)
    assert evaluation.unit_exception == "seeds on a fixed suite"


def test_needs_rows() -> None:
    default = claim(
        kind="association", experiment="arms.v1", outcome="score", x={"covariate": "mass"}
    )
    assert not needs_rows(default)
    assert needs_rows(_spec())
    subset = claim(
        kind="association",
        experiment="arms.v1",
        outcome="score",
        x={"covariate": "mass"},
        unit=["arm"],
        unit_exception="x",
    )
    assert needs_rows(subset) and not needs_rows(subset, ARMS)


def test_unknown_where_name_is_refused() -> None:
    with pytest.raises(ClaimRefused, match=r"^where\.colour"):
        evaluate_claim(_spec(where={"colour": "red"}), _data())


def test_where_matching_nothing_is_inconclusive() -> None:
    evaluation = evaluate_claim(
        claim(
            kind="association",
            experiment="arms.v1",
            outcome="score",
            x={"covariate": "mass"},
            where={"k": 3},
        ),
        _data(),
    )
    assert evaluation.verdict == "inconclusive"
    assert "no units match where" in evaluation.reason


def test_codes_are_sorted_levels() -> None:
    frame = build_frame(_spec(), _data())
    assert np.array_equal(frame.codes("arm"), [0, 0, 1, 1])
