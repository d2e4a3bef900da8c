"""No input reaches a 500 (issue 10, item 1): every reproduction, against a real server.

Each bad body is sent as raw bytes (as an attacker would), and each answer must be a
4xx whose detail names the field or the limit, with nothing stored and every read of
the experiment still answering. One ``gate serve`` per database serves the module (the
tests use names of their own); the PostgreSQL copy is ``slow``.
"""

from __future__ import annotations

import json
import uuid
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url

from gate_service.api.query import MAX_CURSOR
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from schemas.jsonbody import MAX_JSON_DEPTH, json_body_errors
from tests.utils.factories import PAIRWISE, row
from tests.utils.server import start_server

JSON = {"content-type": "application/json"}


@pytest.fixture(scope="module", params=["sqlite", pytest.param("postgres", marks=pytest.mark.slow)])
def server_url(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[str]:
    root = tmp_path_factory.mktemp("inputs")
    if request.param == "sqlite":
        url, drop = f"sqlite:///{root / 'gate.db'}", None
    else:
        import os

        admin_url = os.environ.get("GATE_TEST_POSTGRES_URL")
        if not admin_url:
            pytest.skip("no PostgreSQL server: set GATE_TEST_POSTGRES_URL")
        name = f"gate_test_{uuid.uuid4().hex[:12]}"
        admin = create_engine(admin_url, isolation_level="AUTOCOMMIT")
        with admin.connect() as conn:
            conn.execute(text(f'CREATE DATABASE "{name}"'))
        url = make_url(admin_url).set(database=name).render_as_string(hide_password=False)
        drop = (admin, name)
    database = Database(url)
    upgrade(database.engine)
    database.dispose()
    with start_server(url, root / "server.log") as server:
        yield server.url
    if drop is not None:
        admin, name = drop
        with admin.connect() as conn:
            conn.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        admin.dispose()


@pytest.fixture
def api(server_url: str) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=server_url, timeout=60) as client:
        yield client


@pytest.fixture
def experiment(api: httpx.Client) -> str:
    """A fresh experiment like PAIRWISE plus a category covariate, named for the test."""
    name = f"inputs.{uuid.uuid4().hex[:10]}"
    spec = {**PAIRWISE, "name": name, "covariates": {**PAIRWISE["covariates"], "arm": "category"}}
    assert api.post("/experiments", json=spec).status_code == 201
    return name


def _row(**changes: Any) -> dict[str, Any]:
    out = row()
    out["covariates"]["arm"] = "yes"
    for path, value in changes.items():
        node = out
        *parents, last = path.split("__")
        for key in parents:
            node = node[key]
        node[last] = value
    return out


def _send(api: httpx.Client, method: str, path: str, body: str | bytes) -> httpx.Response:
    raw = body.encode("utf-8", "surrogatepass") if isinstance(body, str) else body
    return api.request(method, path, content=raw, headers=JSON)


def _locs(response: httpx.Response) -> list[list[Any]]:
    assert 400 <= response.status_code < 500, (response.status_code, response.text)
    detail = response.json()["detail"]
    assert isinstance(detail, list), detail
    return [e["loc"] for e in detail]


def _reads_still_answer(api: httpx.Client, name: str, *, rows: int = 0) -> None:
    """Every read of the experiment answers, and holds `rows` rows."""
    page = api.get(f"/experiments/{name}/results")
    assert page.status_code == 200 and len(page.json()["rows"]) == rows, page.text
    for route in ("units", "keys"):
        assert api.get(f"/experiments/{name}/{route}").status_code == 200
    csv = api.get(f"/experiments/{name}/results", params={"format": "csv"})
    assert csv.status_code == 200 and csv.text.startswith("source,target,seed"), csv.text


# -- lone surrogates ------------------------------------------------------------------

#: Where a lone surrogate goes in a row, and the loc the 422 must name.
ROW_STRINGS = [
    ("unit__source", ["body", "rows", 0, "unit", "source"]),
    ("replicate", ["body", "rows", 0, "replicate"]),
    ("covariates__arm", ["body", "rows", 0, "covariates", "arm"]),
    ("producer__run_id", ["body", "rows", 0, "producer", "run_id"]),
]


@pytest.mark.parametrize(("where", "loc"), ROW_STRINGS)
@pytest.mark.parametrize("form", ["escape", "raw bytes"])
def test_a_lone_surrogate_in_a_row_is_a_422_naming_it_and_nothing_is_stored(
    api: httpx.Client, experiment: str, where: str, loc: list[Any], form: str
) -> None:
    body = json.dumps({"rows": [_row(), _row(**{where: "a\ud800b"}), _row(seed=1)]})
    raw: str | bytes = body
    if form == "raw bytes":
        # the 3-byte form of U+D800, which json.loads reads with 'surrogatepass'
        raw = body.replace("\\ud800", "\ud800").encode("utf-8", "surrogatepass")
    answer = _send(api, "POST", f"/experiments/{experiment}/results", raw)
    if form == "escape":
        loc = [loc[0], loc[1], 1, *loc[3:]]
        assert _locs(answer) == [loc]
        assert "surrogate" in answer.json()["detail"][0]["msg"]
    else:
        # raw surrogate bytes are not UTF-8: the body itself is refused, at its byte
        assert _locs(answer) == [["body"]] and "UTF-8" in answer.text
    _reads_still_answer(api, experiment)


def test_a_lone_surrogate_in_an_object_key_is_named(api: httpx.Client) -> None:
    answer = _send(api, "PUT", "/entities/morphology/keyed", '{"attributes": {"\\udfff": 1}}')
    assert _locs(answer) == [["body", "attributes", "\\udfff"]]


@pytest.mark.parametrize(
    ("method", "path", "body", "loc"),
    [
        (
            "PUT",
            "/entities/morphology/surrogate-value",
            {"attributes": {"class": "arm", "features": {"name": "x\udc00"}}},
            ["body", "attributes", "features", "name"],
        ),
        (
            "POST",
            "/experiments",
            {**PAIRWISE, "name": "surrogate.description", "description": "\ud83d"},
            ["body", "description"],
        ),
        (
            "POST",
            "/claims",
            {
                "name": "surrogate-hypothesis",
                "kind": "association",
                "experiment": PAIRWISE["name"],
                "outcome": "transfer_gain",
                "x": {"covariate": "distance"},
                "hypothesis": "\udbff",
            },
            ["body", "hypothesis"],
        ),
    ],
)
def test_a_lone_surrogate_anywhere_is_a_422_naming_it(
    api: httpx.Client, method: str, path: str, body: dict[str, Any], loc: list[Any]
) -> None:
    answer = _send(api, method, path, json.dumps(body))
    assert _locs(answer) == [loc]
    # nothing was stored, and the lists still answer
    assert api.get("/entities/morphology").status_code == 200
    assert "surrogate-value" not in api.get("/entities/morphology").text
    assert api.get("/experiments/surrogate.description").status_code == 404
    assert api.get("/claims/surrogate-hypothesis").status_code == 404


def test_an_entity_name_with_a_surrogate_is_a_422(api: httpx.Client) -> None:
    answer = api.put("/entities/morphology/%ED%A0%80", json={"attributes": {}})
    assert answer.status_code == 422 and _locs(answer) == [["path", "name"]]


def test_a_valid_surrogate_pair_is_a_character(api: httpx.Client, experiment: str) -> None:
    """Only lone surrogates are refused: an escaped pair is one character (here U+1F600)."""
    body = json.dumps({"rows": [_row(unit__source="\U0001f600")]})  # ensure_ascii: a pair
    assert "\\ud83d\\ude00" in body
    answer = _send(api, "POST", f"/experiments/{experiment}/results", body)
    assert answer.status_code == 200, answer.text
    assert api.get(f"/experiments/{experiment}/units").json()["units"][0]["unit"]["source"] == (
        "\U0001f600"
    )


# -- nesting depth ----------------------------------------------------------------------


def _nested(depth: int) -> Any:
    value: Any = "leaf"
    for _ in range(depth):
        value = {"a": value}
    return value


def test_entity_attributes_nested_256_deep_are_refused_and_the_kind_still_lists(
    api: httpx.Client,
) -> None:
    answer = api.put("/entities/deep/e", json={"attributes": _nested(256)})
    assert _locs(answer) == [["body"]]
    detail = answer.json()["detail"][0]
    assert detail["type"] == "json_too_deep" and str(MAX_JSON_DEPTH) in detail["msg"]
    listed = api.get("/entities/deep")
    assert listed.status_code == 200 and listed.json() == []


def test_the_depth_limit_is_exact(api: httpx.Client) -> None:
    """The body's own object counts 1: attributes may nest MAX_JSON_DEPTH - 1 objects."""
    fits = api.put("/entities/deep/fits", json={"attributes": _nested(MAX_JSON_DEPTH - 1)})
    assert fits.status_code == 201, fits.text
    over = api.put("/entities/deep/over", json={"attributes": _nested(MAX_JSON_DEPTH)})
    assert _locs(over) == [["body"]]
    assert [e["name"] for e in api.get("/entities/deep").json()] == ["fits"]


@pytest.mark.parametrize(
    ("method", "path"),
    [
        ("POST", "/experiments"),
        ("POST", "/claims"),
        ("PUT", "/entities/deep/body"),
        ("POST", "/experiments/{experiment}/results"),
    ],
)
@pytest.mark.parametrize("shape", ["arrays", "objects"])
def test_a_body_nested_1000_deep_is_a_422_naming_the_limit(
    api: httpx.Client, experiment: str, method: str, path: str, shape: str
) -> None:
    body = "[" * 1000 + "]" * 1000 if shape == "arrays" else '{"a":' * 1000 + "1" + "}" * 1000
    answer = _send(api, method, path.format(experiment=experiment), body)
    assert answer.status_code == 422, answer.text
    assert f"deeper than {MAX_JSON_DEPTH} levels" in answer.json()["detail"][0]["msg"]


@pytest.mark.parametrize(
    "body",
    [
        "[" * 1000 + "]" * 1000,
        '{"rows": [' + '{"a":' * 100 + "1" + "}" * 100 + "]}",
        '{"rows": [{"unit": {"source": "\\ud800", "target": "t"}}]}',
        '{"rows": [{"measures": {"transfer_gain": ' + "9" * 400 + "}}]}",
        '{"rows": [{"unit": {"source": "\\ud800"}, "measures": {"n_eval": ' + "1" * 30 + "}}]}",
    ],
    ids=["deep-arrays", "deep-row", "surrogate", "long-integer", "both"],
)
def test_the_results_route_guards_its_body_exactly_as_the_middleware_does(
    api: httpx.Client, experiment: str, body: str
) -> None:
    """POST /results is passed by the body guard (``limits.SELF_GUARDED``): the store runs
    the same checks, so the answer is the guard's own 422, error for error."""
    answer = _send(api, "POST", f"/experiments/{experiment}/results", body)
    assert answer.status_code == 422, answer.text
    assert answer.json()["detail"] == json_body_errors(body.encode())
    assert api.get(f"/experiments/{experiment}/results").json()["rows"] == []


# -- numbers ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "where", ["measures__transfer_gain", "covariates__distance", "measures__n_eval"]
)
def test_an_integer_too_large_for_a_float_is_a_422_naming_it(
    api: httpx.Client, experiment: str, where: str
) -> None:
    body = json.dumps({"rows": [_row(), _row(**{where: 10**400}, seed=1)]})
    answer = _send(api, "POST", f"/experiments/{experiment}/results", body)
    assert _locs(answer) == [["body", "rows", 1, *where.split("__")]]
    assert "64-bit" in answer.text
    _reads_still_answer(api, experiment)


#: Integers just outside the signed 64-bit range: 19 digits, like the range's own ends.
JUST_OUTSIDE = (2**63, 10**19 - 1, -(2**63) - 1)


@pytest.mark.parametrize("value", JUST_OUTSIDE)
@pytest.mark.parametrize(
    "where", ["measures__transfer_gain", "covariates__distance", "measures__n_eval", "replicate"]
)
def test_a_19_digit_integer_outside_64_bits_is_a_422_naming_it(
    api: httpx.Client, experiment: str, where: str, value: int
) -> None:
    """The documented limit is the 64-bit range, not a digit count: 2**63 has 19 digits,
    as 2**63 - 1 does, and was stored (as a count, a replicate, a float)."""
    body = json.dumps({"rows": [_row(), _row(**{"replicate": 1, where: value})]})
    answer = _send(api, "POST", f"/experiments/{experiment}/results", body)
    assert _locs(answer) == [["body", "rows", 1, *where.split("__")]]
    assert "64-bit" in answer.text
    _reads_still_answer(api, experiment)


def test_the_ends_of_the_64_bit_range_are_taken(api: httpx.Client, experiment: str) -> None:
    rows = [_row(replicate=2**63 - 1), _row(replicate=-(2**63))]
    rows.append(_row(replicate=0, measures__transfer_gain=2**63 - 1, measures__n_eval=2**63 - 1))
    answer = _send(api, "POST", f"/experiments/{experiment}/results", json.dumps({"rows": rows}))
    assert answer.status_code == 200, answer.text
    _reads_still_answer(api, experiment, rows=3)


@pytest.mark.parametrize("value", JUST_OUTSIDE)
def test_a_19_digit_integer_outside_64_bits_is_refused_on_every_json_route(
    api: httpx.Client, value: int
) -> None:
    """The body guard refuses it before any route stores it (an entity's attributes)."""
    body = json.dumps({"attributes": {"mass": value}})
    answer = _send(api, "PUT", "/entities/morphology/big", body)
    assert _locs(answer) == [["body", "attributes", "mass"]]
    assert api.get("/entities/morphology").json() == []


def test_a_cursor_beyond_64_bits_is_a_422(api: httpx.Client, experiment: str) -> None:
    results = f"/experiments/{experiment}/results"
    for after in (2**64, 2**63, MAX_CURSOR + 1):
        answer = api.get(results, params={"after": str(after)})
        assert _locs(answer) == [["query", "after"]]
    last = api.get(results, params={"after": str(MAX_CURSOR)})
    assert last.status_code == 200 and last.json()["rows"] == []


def test_a_token_id_beyond_the_stores_integer_is_a_422(api: httpx.Client) -> None:
    """Token ids are SQL INTEGER (32-bit on PostgreSQL, whose driver refused 3e9: 500)."""
    answer = api.delete("/tokens/3000000000")
    assert _locs(answer) == [["path", "token_id"]]
    assert api.delete("/tokens/2147483647").status_code == 404


@pytest.mark.parametrize("level", ["NaN", "Infinity", '{"a": [1]}'])
def test_a_contrast_level_is_a_finite_scalar(
    api: httpx.Client, experiment: str, level: str
) -> None:
    claim = {
        "name": f"levels-{uuid.uuid4().hex[:8]}",
        "kind": "contrast",
        "experiment": experiment,
        "outcome": "transfer_gain",
        "factor": "source",
    }
    body = json.dumps(claim)[:-1] + f', "levels": [{level}, 1]}}'
    answer = _send(api, "POST", "/claims", body)
    assert answer.status_code == 422, answer.text
    assert all(loc[:4] == ["body", "contrast", "levels", 0] for loc in _locs(answer))
    assert api.get(f"/claims/{claim['name']}").status_code == 404


@pytest.mark.parametrize("constant", ["NaN", "Infinity", "-Infinity"])
@pytest.mark.parametrize(
    ("path", "body"),
    [
        ("/experiments", '{"name": %s, "unit_keys": ["a"], "measures": {}}'),
        ("/experiments", '{"name": "x", "description": %s}'),
        ("/claims", '{"name": "c", "kind": "association", "alpha": %s}'),
        ("/claims", '{"kind": "nonsense", "margin": [%s]}'),
    ],
)
def test_nan_inside_a_rejected_body_gets_a_422_that_renders(
    api: httpx.Client, path: str, body: str, constant: str
) -> None:
    answer = _send(api, "POST", path, body % constant)
    assert answer.status_code == 422, answer.text
    assert answer.json()["detail"], answer.text  # strict JSON: parses, and says something


@pytest.mark.parametrize(
    ("kind", "field", "value"),
    [
        ("beats_baseline", "margin", "NaN"),
        ("beats_baseline", "margin", "Infinity"),
        ("beats_baseline", "margin", "3.0"),
        ("beats_baseline", "alpha", "NaN"),
        ("beats_baseline", "alpha", "Infinity"),
        ("beats_baseline", "alpha", "1e-300"),
        ("flatness", "flat_range", "NaN"),
        ("flatness", "flat_range", "Infinity"),
        ("flatness", "flat_range", "1e-300"),
        ("flatness", "allowance", "NaN"),
    ],
)
def test_a_claim_number_out_of_bounds_is_a_422_naming_it(
    api: httpx.Client, experiment: str, kind: str, field: str, value: str
) -> None:
    spec = {
        "beats_baseline": {"outcome": "transfer_gain", "predictor": {"covariate": "distance"}},
        "flatness": {"outcome": "transfer_gain", "x": "distance", "curve_by": "target"},
    }[kind]
    name = f"bounds-{uuid.uuid4().hex[:8]}"
    body = json.dumps({"name": name, "kind": kind, "experiment": experiment, **spec})
    answer = _send(api, "POST", "/claims", body[:-1] + f', "{field}": {value}}}')
    assert _locs(answer) == [["body", kind, field]]
    assert api.get(f"/claims/{name}").status_code == 404


def test_a_tiny_margin_is_a_number_like_any_other(api: httpx.Client, experiment: str) -> None:
    """1e-300 lies inside [-2, 2]: the claim is evaluated (no units: inconclusive)."""
    claim = {
        "name": f"tiny-margin-{uuid.uuid4().hex[:8]}",
        "kind": "beats_baseline",
        "experiment": experiment,
        "outcome": "transfer_gain",
        "predictor": {"covariate": "distance"},
        "margin": 1e-300,
    }
    answer = api.post("/claims", json=claim)
    assert answer.status_code in (200, 201), answer.text
    assert answer.json()["verdict"] == "inconclusive"


def test_a_body_that_is_not_utf8_is_a_422_not_a_400(api: httpx.Client) -> None:
    answer = _send(api, "POST", "/experiments", b'{"name": "\xff\xfe"}')
    assert _locs(answer) == [["body"]] and "UTF-8" in answer.json()["detail"][0]["msg"]


def test_every_limit_is_documented_in_the_openapi(server_url: str) -> None:
    description = httpx.get(f"{server_url}/openapi.json").json()["info"]["description"]
    assert f"nested at most {MAX_JSON_DEPTH} deep" in description
    assert "lone surrogate" in description and "64-bit" in description


def test_a_form_body_is_not_read_as_json(api: httpx.Client) -> None:
    """The guard reads JSON bodies only: a form post is left to its route."""
    answer = api.post("/login", data={"token": "[" * 100})
    assert answer.status_code < 500
