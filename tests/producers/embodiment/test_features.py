from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.distance import pdist, squareform

from producers.embodiment.sim.features import (
    FEATURE_NAMES,
    Normalisation,
    chain_depth,
    distance_matrix,
    feature_table,
    fit_normalisation,
    markdown_table,
    morphology_distance,
    morphology_features,
    sensor_modalities,
)
from producers.embodiment.sim.robots import BASE_TYPES, ROBOTS, load_model

pytestmark = [pytest.mark.mujoco, pytest.mark.usefixtures("menagerie")]


@pytest.fixture(scope="module")
def table() -> np.ndarray:
    return feature_table()


def column(name: str) -> int:
    return FEATURE_NAMES.index(name)


def test_thirteen_features_in_paper_order() -> None:
    assert len(FEATURE_NAMES) == 13
    assert FEATURE_NAMES[:9] == (
        "dof",
        "total_mass",
        "max_payload",
        "action_dim",
        "sensor_modalities",
        "chain_depth",
        "workspace_volume",
        "max_joint_velocity",
        "actuation_frequency",
    )


def test_table_is_finite_and_positive(table: np.ndarray) -> None:
    assert table.shape == (29, 13)
    assert np.isfinite(table).all()
    assert (table[:, :9] > 0).all()
    one_hot = table[:, 9:]
    assert set(np.unique(one_hot)) == {0.0, 1.0}
    np.testing.assert_array_equal(one_hot.sum(axis=1), np.ones(29))


@pytest.mark.parametrize(
    ("robot", "dof", "action_dim", "base"),
    [
        ("panda", 9, 8, "fixed"),
        ("ur5e", 6, 6, "fixed"),
        ("stanford_tidybot", 18, 11, "mobile_wheeled"),
        ("go2", 12, 12, "legged_quadruped"),
        ("spot", 12, 12, "legged_quadruped"),
        ("g1", 29, 29, "legged_biped"),
        ("toddlerbot_2xc", 44, 30, "legged_biped"),
    ],
)
def test_spot_checks_against_the_model(robot: str, dof: int, action_dim: int, base: str) -> None:
    model = load_model(robot)
    values = morphology_features(robot).as_dict()
    free = 6 if robot in {"go2", "spot", "g1", "toddlerbot_2xc"} else 0
    assert values["dof"] == dof == model.nv - free
    assert values["action_dim"] == action_dim == model.nu
    assert values["total_mass"] == pytest.approx(model.body_mass.sum())
    assert values["actuation_frequency"] == pytest.approx(1 / model.opt.timestep)
    assert [values[f"base_{b}"] for b in BASE_TYPES] == [float(b == base) for b in BASE_TYPES]


def test_masses_match_provenance(table: np.ndarray) -> None:
    # Totals listed in menagerie/PROVENANCE.md.
    mass = dict(zip((r.name for r in ROBOTS), table[:, column("total_mass")], strict=True))
    assert mass["panda"] == pytest.approx(17.4519, abs=1e-4)
    assert mass["spot"] == pytest.approx(50.34, abs=1e-2)
    assert mass["apptronik_apollo"] == pytest.approx(80.8978, abs=1e-4)


def test_sensor_modalities_hand_counted() -> None:
    assert sensor_modalities(load_model("panda")) == {"proprioception"}
    assert sensor_modalities(load_model("kinova_gen3")) == {"proprioception", "vision"}
    assert sensor_modalities(load_model("google_barkour_vb")) == {
        "proprioception",
        "inertial",
        "vision",
    }
    assert sensor_modalities(load_model("apptronik_apollo")) == {
        "proprioception",
        "inertial",
        "magnetic",
        "vision",
    }


def test_chain_depth_counts_joints_not_bodies() -> None:
    assert chain_depth(load_model("panda")) == 8  # seven arm joints and a finger
    assert chain_depth(load_model("go2")) == 3  # the free joint does not count
    assert chain_depth(load_model("stanford_tidybot")) == 12  # 3 base + 7 arm + 2 gripper


def test_plausible_ranges(table: np.ndarray) -> None:
    names = [r.name for r in ROBOTS]
    volume = dict(zip(names, table[:, column("workspace_volume")], strict=True))
    # A UR10e reaches ~1.3 m: its hull is a few cubic metres, a toddler's arm a few litres.
    assert 2.0 < volume["ur10e"] < 12.0
    assert volume["toddlerbot_2xc"] < 0.1
    assert volume["ur10e"] > volume["ur5e"]
    payload = dict(zip(names, table[:, column("max_payload")], strict=True))
    assert payload["robotstudio_so101"] < payload["ur5e"]


def test_features_are_deterministic() -> None:
    np.testing.assert_array_equal(
        morphology_features("unitree_h1").values, morphology_features("unitree_h1").values
    )


def test_normalisation_is_a_z_score(table: np.ndarray) -> None:
    norm = fit_normalisation(table)
    z = norm.apply(table)
    varying = table.std(axis=0) > 0
    np.testing.assert_allclose(z.mean(axis=0), 0.0, atol=1e-12)
    np.testing.assert_allclose(z.std(axis=0)[varying], 1.0)
    constant = Normalisation(mean=np.ones(13), std=np.zeros(13))
    np.testing.assert_array_equal(constant.apply(np.full(13, 5.0)), np.zeros(13))


def test_distance_matches_scipy(table: np.ndarray) -> None:
    norm = fit_normalisation(table)
    reference = squareform(pdist(norm.apply(table), metric="euclidean"))
    np.testing.assert_allclose(distance_matrix(table), reference, atol=1e-12)
    assert morphology_distance(table[0], table[1], norm) == pytest.approx(reference[0, 1])
    assert morphology_distance(table[3], table[3], norm) == 0.0


def test_fit_normalisation_validates() -> None:
    with pytest.raises(ValueError, match=r"table: expected shape \(R >= 2, 13\)"):
        fit_normalisation(np.zeros((1, 13)))
    bad = np.zeros((3, 13))
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="table: features must be finite"):
        fit_normalisation(bad)


def test_markdown_has_a_row_per_robot() -> None:
    lines = markdown_table(ROBOTS[:3]).splitlines()
    assert len(lines) == 2 + 3
    assert lines[2].startswith("| panda | arm | 9 | ")
