"""Batch ingestion: every bad input is refused with the field named and nothing stored."""

from __future__ import annotations

import json
from typing import Any

import httpx
import pytest

from tests.utils.factories import NO_REPLICATE, PAIRWISE, pair_rows, row

EXP = PAIRWISE["name"]
RESULTS = f"/experiments/{EXP}/results"


@pytest.fixture
def registered(api: httpx.Client) -> httpx.Client:
    assert api.post("/experiments", json=PAIRWISE).status_code == 201
    return api


def stored(api: httpx.Client, experiment: str = EXP) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = api.get(
        f"/experiments/{experiment}/results", params={"limit": 10000}
    ).json()["rows"]
    return rows


def locs(response: httpx.Response) -> list[list[Any]]:
    return [e["loc"] for e in response.json()["detail"]]


def test_batch_lands_and_identical_repost_counts_duplicates(registered: httpx.Client) -> None:
    rows = pair_rows(5, seeds=2)
    first = registered.post(RESULTS, json={"rows": rows})
    assert first.status_code == 200 and first.json() == {"inserted": 10, "duplicates": 0}
    again = registered.post(RESULTS, json={"rows": rows})
    assert again.json() == {"inserted": 0, "duplicates": 10}
    more = registered.post(RESULTS, json={"rows": rows[:3] + pair_rows(7, seeds=2)[10:]})
    assert more.json() == {"inserted": 4, "duplicates": 3}
    assert len(stored(registered)) == 14


def test_retry_with_another_run_id_is_still_a_duplicate(registered: httpx.Client) -> None:
    registered.post(RESULTS, json={"rows": [row(run_id="first")]})
    answer = registered.post(RESULTS, json={"rows": [row(run_id="retry")]})
    assert answer.json() == {"inserted": 0, "duplicates": 1}
    assert [r["producer"]["run_id"] for r in stored(registered)] == ["first"]


def test_same_key_other_values_is_409_naming_keys_and_stores_nothing(
    registered: httpx.Client,
) -> None:
    registered.post(RESULTS, json={"rows": [row("a", "b", 0)]})
    clash = [row("fresh", "b", 0), row("a", "b", 0, transfer=0.9)]
    answer = registered.post(RESULTS, json={"rows": clash})
    assert answer.status_code == 409
    assert answer.json()["detail"]["keys"] == [
        {"unit": {"source": "a", "target": "b"}, "replicate": 0}
    ]
    assert [r["unit"]["source"] for r in stored(registered)] == ["a"]


def test_conflict_inside_one_batch_is_409_and_stores_nothing(registered: httpx.Client) -> None:
    answer = registered.post(RESULTS, json={"rows": [row(), row(transfer=0.1)]})
    assert answer.status_code == 409
    assert answer.json()["detail"]["keys"] == [
        {"unit": {"source": "ur5e", "target": "panda"}, "replicate": 0}
    ]
    assert stored(registered) == []


def test_identical_rows_inside_one_batch_count_as_duplicates(registered: httpx.Client) -> None:
    answer = registered.post(RESULTS, json={"rows": [row(), row()]})
    assert answer.json() == {"inserted": 1, "duplicates": 1}


def test_covariates_must_agree_across_replicates_in_a_batch(registered: httpx.Client) -> None:
    answer = registered.post(RESULTS, json={"rows": [row(seed=0), row(seed=1, distance=9.0)]})
    assert answer.status_code == 422
    assert locs(answer) == [["body", "rows", 1, "covariates"]]
    assert stored(registered) == []


def test_covariates_must_agree_with_stored_replicates(registered: httpx.Client) -> None:
    registered.post(RESULTS, json={"rows": [row(seed=0)]})
    answer = registered.post(
        RESULTS, json={"rows": [row("x", "y", 0), row(seed=1, class_match=False)]}
    )
    assert answer.status_code == 409
    assert answer.json()["detail"]["keys"] == [
        {"unit": {"source": "ur5e", "target": "panda"}, "replicate": 1}
    ]
    assert len(stored(registered)) == 1


def _with(base: dict[str, Any], path: list[str], value: Any) -> dict[str, Any]:
    out = json.loads(json.dumps(base))
    node = out
    for key in path[:-1]:
        node = node[key]
    if value is _DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return out


_DELETE = object()

BAD_ROWS = [
    # (case, path to change, new value, expected loc of the error)
    ("missing unit key", ["unit", "target"], _DELETE, ["body", "rows", 1, "unit", "target"]),
    ("extra unit key", ["unit", "robot"], "x", ["body", "rows", 1, "unit", "robot"]),
    ("missing replicate", ["replicate"], _DELETE, ["body", "rows", 1, "replicate"]),
    ("missing measure", ["measures", "n_eval"], _DELETE, ["body", "rows", 1, "measures", "n_eval"]),
    ("undeclared measure", ["measures", "reward"], 1.0, ["body", "rows", 1, "measures", "reward"]),
    (
        "proportion above 1",
        ["measures", "success_transfer"],
        1.5,
        ["body", "rows", 1, "measures", "success_transfer"],
    ),
    (
        "proportion below 0",
        ["measures", "success_scratch"],
        -0.01,
        ["body", "rows", 1, "measures", "success_scratch"],
    ),
    ("negative count", ["measures", "n_eval"], -1, ["body", "rows", 1, "measures", "n_eval"]),
    ("fractional count", ["measures", "n_eval"], 2.5, ["body", "rows", 1, "measures", "n_eval"]),
    ("zero trials", ["measures", "n_eval"], 0, ["body", "rows", 1, "measures", "n_eval"]),
    (
        "string measure",
        ["measures", "transfer_gain"],
        "0.1",
        ["body", "rows", 1, "measures", "transfer_gain", "int"],
    ),
    (
        "bool measure",
        ["measures", "transfer_gain"],
        True,
        ["body", "rows", 1, "measures", "transfer_gain", "int"],
    ),
    (
        "missing covariate",
        ["covariates", "distance"],
        _DELETE,
        ["body", "rows", 1, "covariates", "distance"],
    ),
    (
        "undeclared covariate",
        ["covariates", "mass"],
        1.0,
        ["body", "rows", 1, "covariates", "mass"],
    ),
    (
        "bool covariate as number",
        ["covariates", "class_match"],
        1,
        ["body", "rows", 1, "covariates", "class_match"],
    ),
    (
        "real covariate as string",
        ["covariates", "distance"],
        "far",
        ["body", "rows", 1, "covariates", "distance"],
    ),
    ("unknown row field", ["weight"], 1, ["body", "rows", 1, "weight"]),
    ("unit value not a string", ["unit", "source"], 3, ["body", "rows", 1, "unit", "source"]),
    ("bad producer", ["producer", "run_id"], _DELETE, ["body", "rows", 1, "producer", "run_id"]),
]


@pytest.mark.parametrize(("case", "path", "value", "loc"), BAD_ROWS, ids=[c[0] for c in BAD_ROWS])
def test_bad_row_is_422_naming_the_field_and_stores_nothing(
    client: httpx.Client, case: str, path: list[str], value: Any, loc: list[Any]
) -> None:
    # In-process on both databases; test_bad_row_over_real_http covers the socket path.
    assert client.post("/experiments", json=PAIRWISE).status_code == 201
    rows = [row("good", "t", 0), _with(row(), path, value)]
    answer = client.post(RESULTS, json={"rows": rows})
    assert answer.status_code == 422, answer.text
    assert loc in locs(answer), answer.text
    assert stored(client) == []


def test_bad_row_over_real_http(registered: httpx.Client) -> None:
    rows = [row("good", "t", 0), _with(row(), ["measures", "success_transfer"], 2.0)]
    answer = registered.post(RESULTS, json={"rows": rows})
    assert answer.status_code == 422
    assert locs(answer) == [["body", "rows", 1, "measures", "success_transfer"]]
    assert stored(registered) == []


@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity"])
def test_non_finite_real_is_422(registered: httpx.Client, token: str) -> None:
    good = row()
    good["measures"]["transfer_gain"] = "__X__"
    body = json.dumps({"rows": [good]}).replace('"__X__"', token)
    answer = registered.post(RESULTS, content=body, headers={"content-type": "application/json"})
    assert answer.status_code == 422
    assert ["body", "rows", 0, "measures", "transfer_gain"] in locs(answer)
    assert stored(registered) == []


def test_replicate_on_an_experiment_without_replicates_is_422(api: httpx.Client) -> None:
    api.post("/experiments", json=NO_REPLICATE)
    bad = {"unit": {"target": "panda"}, "replicate": 0, "measures": {"score": 1.0}}
    answer = api.post("/experiments/plain.v1/results", json={"rows": [bad]})
    assert answer.status_code == 422
    assert locs(answer) == [["body", "rows", 0, "replicate"]]
    good = {"unit": {"target": "panda"}, "measures": {"score": 1.0}}
    assert api.post("/experiments/plain.v1/results", json={"rows": [good]}).json()["inserted"] == 1


def test_malformed_json_is_422(registered: httpx.Client) -> None:
    answer = registered.post(
        RESULTS, content=b'{"rows": [', headers={"content-type": "application/json"}
    )
    assert answer.status_code == 422
    assert stored(registered) == []


def test_empty_batch_is_422(registered: httpx.Client) -> None:
    answer = registered.post(RESULTS, json={"rows": []})
    assert answer.status_code == 422
    assert ["body", "rows"] in locs(answer)


def test_unknown_experiment_is_404(api: httpx.Client) -> None:
    answer = api.post("/experiments/nope.v1/results", json={"rows": [row()]})
    assert answer.status_code == 404
    assert "nope.v1" in answer.json()["detail"]
    assert api.get("/experiments/nope.v1/units").status_code == 404
    assert api.get("/experiments/nope.v1/results?format=csv").status_code == 404


def test_more_than_10000_rows_is_413(registered: httpx.Client) -> None:
    answer = registered.post(RESULTS, json={"rows": pair_rows(10_001)})
    assert answer.status_code == 413
    assert "10000" in answer.json()["detail"]
    assert stored(registered) == []


def test_body_over_the_byte_limit_is_413(registered: httpx.Client) -> None:
    padding = "x" * (33 * 1024 * 1024)
    answer = registered.post(
        RESULTS,
        content=b'{"rows": [], "pad": "' + padding.encode() + b'"}',
        headers={"content-type": "application/json"},
    )
    assert answer.status_code == 413
    assert stored(registered) == []


def test_units_collapse_replicates(registered: httpx.Client) -> None:
    rows = [
        row("a", "b", 0, transfer=0.40, scratch=0.20, n_eval=50),
        row("a", "b", 1, transfer=0.60, scratch=0.30, n_eval=50),
        row("a", "b", 2, transfer=0.50, scratch=0.10, n_eval=100),
        row("c", "b", 0, transfer=0.25, scratch=0.5, n_eval=20),
    ]
    registered.post(RESULTS, json={"rows": rows})
    table = registered.get(f"/experiments/{EXP}/units").json()
    assert (table["n_units"], table["n_rows"]) == (2, 4)
    first = table["units"][0]
    assert first["unit"] == {"source": "a", "target": "b"} and first["n_replicates"] == 3
    # pooled: (20 + 30 + 50) / 200 successes over trials; (10 + 15 + 10) / 200
    assert first["measures"]["success_transfer"] == pytest.approx(100 / 200, abs=1e-15)
    assert first["measures"]["success_scratch"] == pytest.approx(35 / 200, abs=1e-15)
    assert first["measures"]["n_eval"] == 200
    # a real measure is the plain mean over replicates
    assert first["measures"]["transfer_gain"] == pytest.approx((0.2 + 0.3 + 0.4) / 3, abs=1e-15)
    assert first["covariates"] == {"class_match": True, "distance": 1.7}
    assert table["data_hash"].startswith("sha256:")
    assert registered.get(f"/experiments/{EXP}/units").json() == table


def test_csv_export(registered: httpx.Client) -> None:
    registered.post(RESULTS, json={"rows": [row("a", "b", 0), row("a", "b", 1)]})
    answer = registered.get(RESULTS, params={"format": "csv"})
    assert answer.headers["content-type"].startswith("text/csv")
    lines = answer.text.strip().splitlines()
    assert lines[0] == (
        "source,target,seed,success_transfer,success_scratch,transfer_gain,n_eval,"
        "distance,class_match,producer_name,producer_version,run_id"
    )
    assert lines[1].startswith("a,b,0,0.42,0.38,") and lines[1].endswith(
        ",50,1.7,True,embodiment,0.1.0,r1"
    )
    assert len(lines) == 3


def test_results_pagination(registered: httpx.Client) -> None:
    registered.post(RESULTS, json={"rows": pair_rows(25)})
    seen, after = [], 0
    while True:
        page = registered.get(RESULTS, params={"limit": 10, "after": after}).json()
        seen += [r["unit"]["source"] for r in page["rows"]]
        if page["next_after"] is None:
            break
        after = page["next_after"]
    assert seen == [f"s{i}" for i in range(25)]


def test_keys_lists_what_a_producer_skips(registered: httpx.Client) -> None:
    registered.post(RESULTS, json={"rows": [row("a", "b", 1), row("a", "b", 0)]})
    keys = registered.get(f"/experiments/{EXP}/keys").json()["keys"]
    assert keys == [
        {"unit": {"source": "a", "target": "b"}, "replicate": 0},
        {"unit": {"source": "a", "target": "b"}, "replicate": 1},
    ]
