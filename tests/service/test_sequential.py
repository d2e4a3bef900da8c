"""Looks at growing data through the service (issue 27): each evaluation on new data is
a look, stored on its verdict; the same data are never a new look; a plan makes early
looks interim; a decided claim stays decided; the dashboard and history count interim.

On a real SQLite file and on PostgreSQL (the `client` fixture), in-process."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient

from gate_service.stats.sequential import group_sequential_boundaries

EXP = "seq.noise.v1"
EXPERIMENT = {
    "name": EXP,
    "unit_keys": ["seed"],
    "measures": {"a": {"type": "real"}, "b": {"type": "real"}},
}


def _rows(start: int, n: int, effect: float, rng: np.random.Generator) -> list[dict[str, Any]]:
    return [
        {
            "unit": {"seed": f"{i:04d}"},
            "measures": {"a": float(effect + rng.standard_normal()), "b": 0.0},
        }
        for i in range(start, start + n)
    ]


def _claim(**fields: Any) -> dict[str, Any]:
    return {
        "name": "lift",
        "kind": "contrast",
        "experiment": EXP,
        "measures": ["a", "b"],
        "direction": "greater",
        "n_boot": 500,
        **fields,
    }


def _setup(client: TestClient) -> None:
    assert client.post("/experiments", json=EXPERIMENT).status_code == 201


def _post(client: TestClient, rows: list[dict[str, Any]]) -> None:
    client.post(f"/experiments/{EXP}/results", json={"rows": rows}).raise_for_status()


def _evaluate(client: TestClient) -> dict[str, Any]:
    answer = client.post("/claims/lift/evaluate")
    answer.raise_for_status()
    body: dict[str, Any] = answer.json()
    return body


def test_open_ended_looks_count_new_data_only(client: TestClient) -> None:
    _setup(client)
    rng = np.random.default_rng(0)
    _post(client, _rows(0, 10, 0.0, rng))
    first = client.post("/claims", json=_claim()).json()
    look = first["sequential"]
    assert look["rule"] == "open_ended" and look["look"] == 1
    assert look["look_alpha"] == pytest.approx(6 * 0.05 / math.pi**2)
    # the same data again: the stored verdict, not a new look
    again = _evaluate(client)
    assert again["sequential"]["look"] == 1 and again["evaluated_at"] == first["evaluated_at"]
    _post(client, _rows(10, 10, 0.0, rng))
    second = _evaluate(client)
    assert second["sequential"]["look"] == 2
    assert second["sequential"]["look_alpha"] == pytest.approx(6 * 0.05 / (4 * math.pi**2))
    assert second["sequential"]["prior_looks"] == [10.0]
    history = client.get("/claims/lift/verdicts").json()
    assert [v["sequential"]["look"] for v in history] == [2, 1]


def test_a_plan_makes_early_looks_interim_and_a_crossing_final(client: TestClient) -> None:
    _setup(client)
    # seed 3: at seed 1 the first 12 normal differences happen to be skewed (g1 -1.69), and
    # the small-n skew guard of issue 25 makes that look inconclusive (its power cost)
    rng = np.random.default_rng(3)
    _post(client, _rows(0, 12, 3.0, rng))
    claim = _claim(plan={"units": 48}, sequential={"looks": 4, "spending": "pocock"})
    first = client.post("/claims", json=claim).json()
    assert first["verdict"] in ("interim", "pass")
    look = first["sequential"]
    assert look["rule"] == "group_sequential" and look["information_fraction"] == 0.25
    expected = group_sequential_boundaries([0.25], alpha=0.025, spending="pocock")
    assert look["boundary"] == pytest.approx(float(expected.upper[0]))
    assert look["look_alpha"] == pytest.approx(2 * float(expected.nominal[0]))
    verdicts = [first]
    for start in (12, 24, 36):
        if verdicts[-1]["sequential"]["final"]:
            break
        _post(client, _rows(start, 12, 3.0, rng))
        verdicts.append(_evaluate(client))
    decided = verdicts[-1]
    assert decided["verdict"] == "pass" and decided["sequential"]["final"]
    assert decided["sequential"]["decision"] == "pass"
    # later data do not reopen it
    _post(client, _rows(100, 12, -3.0, rng))
    later = _evaluate(client)
    assert later["verdict"] == "pass" and later["reason"].startswith("final at look")
    assert later["sequential"]["counted"] is False


def test_interim_before_the_plan_on_the_dashboard(client: TestClient) -> None:
    _setup(client)
    rng = np.random.default_rng(2)
    _post(client, _rows(0, 8, 0.0, rng))
    verdict = client.post("/claims", json=_claim(plan={"units": 100})).json()
    assert verdict["verdict"] == "interim"
    assert verdict["decision_p"] is None
    assert verdict["sequential"]["rule"] == "planned"
    assert verdict["sequential"]["information_fraction"] == 0.08
    board = client.get("/verdicts").json()
    assert board["summary"]["interim"] == 1 and board["summary"]["fail"] == 0
    only = client.get("/verdicts", params={"verdict": "interim"}).json()
    assert [v["claim"] for v in only["verdicts"]] == ["lift"]


def test_single_look_keeps_the_single_test(client: TestClient) -> None:
    _setup(client)
    _post(client, _rows(0, 12, 3.0, np.random.default_rng(3)))
    verdict = client.post("/claims", json=_claim(sequential={"looks": 1})).json()
    assert verdict["verdict"] == "pass" and verdict["ci_level"] == 0.95
    assert verdict["sequential"]["rule"] == "single"
    assert verdict["sequential"]["look_alpha"] == 0.05


def test_a_claim_without_the_new_fields_keeps_its_hash(client: TestClient) -> None:
    _setup(client)
    _post(client, _rows(0, 8, 0.0, np.random.default_rng(4)))
    # the scheme stated: an omitted one now means the design's (issue 25), which changes the
    # hash; ea967cb's default was iid, dumped the same as a stated iid
    client.post("/claims", json=_claim(bootstrap={"scheme": "iid"}))
    info = client.get("/claims/lift").json()
    assert "plan" not in info["spec"] and "sequential" not in info["spec"]
    # the hash of the same claim computed before these fields existed (at ea967cb)
    assert info["spec_hash"] == EXPECTED_HASH


EXPECTED_HASH = "sha256:eb9044a5625bfb7488d2924fbc138cb02e13a9a6479885ed7ff1c52409c707d7"


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"sequential": {"looks": 0}}, '"sequential","looks"'),
        ({"sequential": {"spending": "pocock"}}, "needs looks"),
        ({"sequential": {"method": "anytime", "looks": 3}}, "anytime takes no looks"),
        ({"plan": {}}, "exactly one of units or per_key"),
        ({"sequential": {"looks": 1, "futility": {"beta": 0.2}}}, "single look"),
    ],
)
def test_bad_sequential_fields_are_refused(
    client: TestClient, fields: dict[str, Any], message: str
) -> None:
    _setup(client)
    answer = client.post("/claims", json=_claim(**fields))
    assert answer.status_code == 422 and message in answer.text
    assert client.get("/claims").json() == []


def test_anytime_is_for_contrasts_only(client: TestClient) -> None:
    _setup(client)
    claim = {
        "name": "assoc",
        "kind": "association",
        "experiment": EXP,
        "outcome": "a",
        "x": {"measure": "b"},
        "sequential": {"method": "anytime"},
    }
    answer = client.post("/claims", json=claim)
    assert answer.status_code == 422 and "anytime is for a contrast" in answer.text
