"""The committed rows can be regenerated (issue 26 #4): fixed items re-run through the
embodiment producer, in this process, must give exactly the rows under ``data/``.

Each case is one committed row: its experiment's CSV, the plan it came from, its unit and
seed. The producer builds the item from the plan (the same budget and parameters the
committed run had), runs it on the MuJoCo C backend and its measures must equal the CSV's
to the last printed digit. A row that fails this no longer follows from the code.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path

import pytest

from producers.embodiment.producer import EmbodimentProducer

DATA = Path(__file__).resolve().parents[2] / "data"

# (csv, plan, unit, seed): same-body items and cross-body pairs, one of them on the
# quadrupeds' locomotion task on the task-frame path (the §4.5 experiment's own
# locomotion.v2 rows are not committed yet, issue 26)
CASES = [
    ("embodiment.samebody.v2", "samebody-arm", {"source": "ur5e", "target": "ur5e"}, 0),
    ("embodiment.samebody.v2", "samebody-arm", {"source": "ur10e", "target": "panda"}, 3),
    (
        "embodiment.samebody_humanoid.v1",
        "samebody-humanoid",
        {"source": "robotis_op3", "target": "fourier_n1"},
        2,
    ),
    (
        "embodiment.samebody_quadruped.v2",
        "samebody-quadruped-v2",
        {"source": "unitree_go1", "target": "unitree_go1"},
        5,
    ),
]

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not os.environ.get("MENAGERIE_ROOT"), reason="needs the robot models (MENAGERIE_ROOT)"
    ),
]


def committed_row(experiment: str, unit: dict[str, str], seed: int) -> dict[str, str]:
    with (DATA / f"{experiment}.csv").open(newline="") as handle:
        rows = [
            r
            for r in csv.DictReader(handle)
            if int(r["seed"]) == seed and all(r[k] == v for k, v in unit.items())
        ]
    assert len(rows) == 1, f"{experiment}: {len(rows)} rows for {unit} at seed {seed}"
    return rows[0]


@pytest.mark.parametrize(("experiment", "plan", "unit", "seed"), CASES)
def test_a_committed_row_is_regenerated_exactly(
    experiment: str, plan: str, unit: dict[str, str], seed: int
) -> None:
    producer = EmbodimentProducer()
    [item] = [
        w
        for w in producer.work(plan)
        if w.experiment == experiment and w.unit == unit and w.replicate == seed
    ]
    [row] = producer.run(item)
    want = committed_row(experiment, unit, seed)
    for name, value in row.measures.items():
        assert float(want[name]) == float(value), (name, want[name], value)
    for name, value in row.covariates.items():
        assert want[name] == str(value), name
