"""Every shape of experiment can hold rows (issue 24, D1).

An experiment that declared covariates and no replicate key could never hold a row: the
ingest's compiled decoder put an optional field before a required one, and msgspec
refused to build it (a 500 on every post, plain or ``?dry_run=``). This property test
draws experiment shapes (with or without a replicate key of either type, zero to three
measures of each type with or without trials, zero to three covariates of each type,
zero to two entity-bound unit keys) and posts a batch to each through the HTTP API, on
SQLite and on PostgreSQL: the dry run and the real post both count the rows, the rows
read back as sent, and the unit table holds every unit. It goes through the API only,
so it holds whatever the ingest path behind the route becomes.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

_counter = itertools.count()

MEASURE_TYPES = ("proportion", "count", "real")
COVARIATE_TYPES = ("real", "bool", "category")


@st.composite
def shapes(draw: st.DrawFn) -> dict[str, Any]:
    n_keys = draw(st.integers(1, 3))
    unit_keys = [f"k{i}" for i in range(n_keys)]
    replicate = draw(st.sampled_from([None, "int", "str"]))
    measures: dict[str, Any] = {}
    for i, kind in enumerate(
        draw(st.lists(st.sampled_from(MEASURE_TYPES), min_size=1, max_size=4))
    ):
        measures[f"m{i}"] = {"type": kind}
    proportions = [n for n, m in measures.items() if m["type"] == "proportion"]
    if proportions and draw(st.booleans()):
        measures["n_trials"] = {"type": "count"}
        for name in proportions:
            measures[name]["trials"] = "n_trials"
    covariates = {
        f"c{i}": kind
        for i, kind in enumerate(draw(st.lists(st.sampled_from(COVARIATE_TYPES), max_size=3)))
    }
    bound = draw(st.lists(st.sampled_from(unit_keys), unique=True, max_size=2))
    spec: dict[str, Any] = {
        "name": f"shape.{next(_counter)}",
        "unit_keys": unit_keys,
        "measures": measures,
    }
    if replicate is not None:
        spec["replicate_key"] = "seed"
    if covariates:
        spec["covariates"] = covariates
    if bound:
        spec["entities"] = {key: f"thing{spec['name'][6:]}" for key in bound}
    n_units = draw(st.integers(1, 4))
    n_reps = draw(st.integers(1, 3)) if replicate is not None else 1
    return {"spec": spec, "replicate": replicate, "n_units": n_units, "n_reps": n_reps}


def _value(kind: str, i: int) -> Any:
    return {
        "proportion": (i % 5) / 4,
        "count": i + 1,
        "real": i * 0.5 - 1.25,
        "bool": i % 2 == 0,
        "category": f"cat-{i % 3}",
    }[kind]


def _rows(shape: dict[str, Any]) -> list[dict[str, Any]]:
    spec = shape["spec"]
    out = []
    for unit in range(shape["n_units"]):
        for rep in range(shape["n_reps"]):
            measures = {}
            for name, m in spec["measures"].items():
                measures[name] = 10 if name == "n_trials" else _value(m["type"], unit + rep)
            row: dict[str, Any] = {
                "unit": {key: f"u{unit}" for key in spec["unit_keys"]},
                "measures": measures,
                "producer": {"name": "shapes", "version": "1", "run_id": "r"},
            }
            if "covariates" in spec:  # unit-level: the same for every replicate
                row["covariates"] = {n: _value(k, unit) for n, k in spec["covariates"].items()}
            if shape["replicate"] == "int":
                row["replicate"] = rep
            elif shape["replicate"] == "str":
                row["replicate"] = f"rep-{rep}"
            out.append(row)
    return out


@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(shape=shapes())
def test_every_experiment_shape_holds_rows(client: TestClient, shape: dict[str, Any]) -> None:
    spec = shape["spec"]
    name = spec["name"]
    assert client.post("/experiments", json=spec).status_code in (200, 201)
    for kind in set(spec.get("entities", {}).values()):
        for unit in range(shape["n_units"]):
            put = client.put(f"/entities/{kind}/u{unit}", json={"attributes": {"class": "x"}})
            assert put.status_code in (200, 201), put.text
    rows = _rows(shape)
    body = {"rows": rows}
    dry = client.post(f"/experiments/{name}/results", params={"dry_run": "true"}, json=body)
    assert dry.status_code == 200, (spec, dry.text)
    assert dry.json() == {"inserted": len(rows), "duplicates": 0}
    posted = client.post(f"/experiments/{name}/results", json=body)
    assert posted.status_code == 200, (spec, posted.text)
    assert posted.json() == {"inserted": len(rows), "duplicates": 0}
    again = client.post(f"/experiments/{name}/results", json=body)
    assert again.json() == {"inserted": 0, "duplicates": len(rows)}
    stored = client.get(f"/experiments/{name}/results").json()["rows"]
    assert len(stored) == len(rows)
    for sent, got in zip(rows, stored, strict=True):
        assert got["unit"] == sent["unit"]
        assert got["replicate"] == sent.get("replicate")
        assert got["covariates"] == sent.get("covariates", {})
        for measure, value in sent["measures"].items():
            assert math.isclose(got["measures"][measure], value), (measure, got, sent)
    units = client.get(f"/experiments/{name}/units")
    assert units.status_code == 200, units.text
    assert len(units.json()["units"]) == shape["n_units"]
