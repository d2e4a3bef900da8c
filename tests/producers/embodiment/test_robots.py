from __future__ import annotations

import json
import os
from collections import Counter
from pathlib import Path

import mujoco
import mujoco_menagerie
import pytest

from producers.embodiment.sim.robots import (
    ROBOT_NAMES,
    ROBOTS,
    UnknownRobot,
    get_robot,
    load_model,
    load_spec,
)
from producers.embodiment.sim.welding import effector_point


def test_suite_is_paper_table_1() -> None:
    assert len(ROBOTS) == 29
    assert len(set(ROBOT_NAMES)) == 29
    assert Counter(r.robot_class for r in ROBOTS) == {"arm": 14, "quadruped": 7, "humanoid": 8}
    assert {r.name for r in ROBOTS if r.base_type == "mobile_wheeled"} == {"stanford_tidybot"}


def test_table_matches_robots_json() -> None:
    root = os.environ.get("MENAGERIE_ROOT")
    listing = Path(root, "robots.json") if root else None
    if listing is None or not listing.is_file():
        pytest.skip("no robots.json beside the models")
    entries = {e["name"]: e for e in json.loads(listing.read_text())}
    assert set(entries) == set(ROBOT_NAMES)
    for r in ROBOTS:
        e = entries[r.name]
        assert (r.registry, r.robot_class, r.model_entry) == (
            e["registry"],
            e["class"],
            e["model_entry"],
        )


def test_registry_knows_every_entry_point() -> None:
    # Metadata only: no download.
    for r in ROBOTS:
        assert r.model_entry in mujoco_menagerie.get(r.registry).entry_names


def test_unknown_robot_names_the_parameter() -> None:
    with pytest.raises(UnknownRobot, match="robot: 'pandas' is not one of the 29 bodies"):
        get_robot("pandas")


@pytest.mark.mujoco
@pytest.mark.usefixtures("menagerie")
def test_models_load_and_are_cached() -> None:
    for r in ROBOTS:
        model = load_model(r)
        assert isinstance(model, mujoco.MjModel)
        assert load_model(r.name) is model
        body, _ = effector_point(model, r)
        assert body in {model.body(b).name for b in range(model.nbody)}


@pytest.mark.mujoco
@pytest.mark.usefixtures("menagerie")
def test_spec_is_fresh_each_time() -> None:
    assert load_spec("ur5e") is not load_spec("ur5e")
