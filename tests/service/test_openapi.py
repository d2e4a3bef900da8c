"""An API a newcomer can use from /docs alone: the pages work offline and need no token,
every operation documents its errors, every field has a description, every request body
an example that the service accepts, and an unknown query parameter is a 422 naming it."""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated, Any, get_args

import pytest
from fastapi import Depends, FastAPI, Query
from fastapi.testclient import TestClient
from pydantic import BaseModel, ConfigDict, TypeAdapter

from gate_service.api.app import create_app
from gate_service.api.examples import CLAIM_EXAMPLES
from gate_service.api.query import reject_unknown_query
from gate_service.db import tokens
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.settings import Settings
from schemas import ClaimSpec, EntityAttributes, ExperimentSpec, ResultBatch

METHODS = {"get", "put", "post", "delete", "patch"}
#: a URL inside an attribute or a JS string of the docs pages
_URL = re.compile(r"""(?:src|href|spec-url)=["']([^"']+)["']|url:\s*["']([^"']+)["']""")


@pytest.fixture(scope="module")
def secured(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    """An in-process app on a migrated SQLite file where a token exists (auth is on)."""
    path: Path = tmp_path_factory.mktemp("openapi") / "gate.db"
    database = Database(f"sqlite:///{path}")
    upgrade(database.engine)
    with database.session() as session:
        tokens.create(session, "admin", "test-openapi")
    with TestClient(create_app(Settings(database_url=database.url), database)) as client:
        yield client
    database.dispose()


@pytest.fixture(scope="module")
def document(secured: TestClient) -> dict[str, Any]:
    answer = secured.get("/openapi.json")
    assert answer.status_code == 200
    body: dict[str, Any] = answer.json()
    return body


def _operations(document: dict[str, Any]) -> Iterator[tuple[str, str, dict[str, Any]]]:
    for path, methods in document["paths"].items():
        for method, operation in methods.items():
            if method in METHODS:
                yield method, path, operation


def _resolve(schema: dict[str, Any], document: dict[str, Any]) -> dict[str, Any]:
    while "$ref" in schema:
        schema = document["components"]["schemas"][schema["$ref"].rsplit("/", 1)[-1]]
    return schema


# --- /docs and /redoc offline ---------------------------------------------------------


@pytest.mark.parametrize("page", ["/docs", "/redoc"])
def test_docs_pages_reference_only_local_assets_that_answer(secured: TestClient, page: str) -> None:
    html = secured.get(page)
    assert html.status_code == 200 and html.headers["content-type"].startswith("text/html")
    assert "http://" not in html.text and "https://" not in html.text
    urls = {a or b for a, b in _URL.findall(html.text)}
    scripts = {u for u in urls if u.endswith(".js")}
    assert "/openapi.json" in urls and scripts, urls
    for url in urls:
        assert url.startswith("/") and not url.startswith("//"), url
        asset = secured.get(url)  # no token: the pages and their assets are public
        assert asset.status_code == 200, url
        assert len(asset.content) > 1000, url
    script = secured.get(scripts.pop()).text
    assert ("SwaggerUIBundle" if page == "/docs" else "Redoc") in script


def test_docs_need_no_token_while_the_api_does(secured: TestClient) -> None:
    for path in ("/docs", "/redoc", "/openapi.json", "/docs/oauth2-redirect", "/healthz"):
        assert secured.get(path).status_code == 200, path
    assert secured.get("/experiments").status_code == 401
    assert secured.get("/docs/assets/no-such-file.js").status_code == 404


def test_the_swagger_page_asks_no_online_validator(secured: TestClient) -> None:
    assert '"validatorUrl": null' in secured.get("/docs").text


# --- errors, descriptions, examples in /openapi.json ------------------------------------


def _request_without_token(client: TestClient, method: str, path: str) -> int:
    concrete = re.sub(r"\{[^}]+\}", "x", path)
    return client.request(method.upper(), concrete).status_code


def test_every_operation_documents_its_errors(
    secured: TestClient, document: dict[str, Any]
) -> None:
    missing: list[str] = []
    public = set()
    for method, path, operation in _operations(document):
        codes = set(operation["responses"])
        where = f"{method.upper()} {path}"
        if "422" not in codes:
            missing.append(f"{where}: 422")
        # which routes need a role is what the service does, not what the document says
        if _request_without_token(secured, method, path) == 401:
            missing += [f"{where}: {c}" for c in ("401", "403") if c not in codes]
        else:
            public.add((method, path))
        if "requestBody" in operation and "413" not in codes:
            missing.append(f"{where}: 413")
        if re.match(r"^/(experiments|claims)/\{name\}", path) and "404" not in codes:
            missing.append(f"{where}: 404")
        for code in codes - {"200", "201"}:
            content = operation["responses"][code]["content"]["application/json"]
            if content["schema"] != {"$ref": "#/components/schemas/ErrorDetail"}:
                missing.append(f"{where}: {code} is not an ErrorDetail")
            if "detail" not in content.get("example", {}):
                missing.append(f"{where}: {code} has no example")
    assert not missing, "\n".join(missing)
    assert public == {("get", "/healthz")}


def test_writes_document_their_conflicts(document: dict[str, Any]) -> None:
    writes = [
        ("post", "/experiments"),
        ("put", "/entities/{kind}/{name}"),
        ("post", "/experiments/{name}/results"),
        ("post", "/claims"),
    ]
    for method, path in writes:
        assert "409" in document["paths"][path][method]["responses"], (method, path)
    conflict = document["paths"]["/entities/{kind}/{name}"]["put"]["responses"]["409"]
    assert "force=true" in conflict["description"]


def test_every_property_of_every_component_has_a_description(document: dict[str, Any]) -> None:
    missing = [
        f"{name}.{field}"
        for name, schema in document["components"]["schemas"].items()
        for field, spec in schema.get("properties", {}).items()
        if not spec.get("description")
    ]
    assert not missing, "properties without a description:\n" + "\n".join(sorted(missing))
    schemas = document["components"]["schemas"]
    for wire in ("ExperimentSpec", "EntityInfo", "ResultBatch", "ResultRow", "UnitTable"):
        assert wire in schemas, wire
    for error in ("ErrorDetail", "LocatedError", "KeyConflict"):
        assert error in schemas, error


def _examples(body: dict[str, Any], document: dict[str, Any]) -> list[Any]:
    media = body["content"]["application/json"]
    found = [e["value"] for e in media.get("examples", {}).values()]
    found += [media["example"]] if "example" in media else []
    found += _resolve(media["schema"], document).get("examples", [])
    return found


def test_every_request_body_has_an_example(document: dict[str, Any]) -> None:
    bodies = {
        (method, path): operation["requestBody"]
        for method, path, operation in _operations(document)
        if "requestBody" in operation
    }
    assert set(bodies) >= {
        ("post", "/experiments"),
        ("put", "/entities/{kind}/{name}"),
        ("post", "/experiments/{name}/results"),
        ("post", "/claims"),
    }
    for where, body in bodies.items():
        assert _examples(body, document), where
    claims = bodies["post", "/claims"]["content"]["application/json"]["examples"]
    kinds = {example["value"]["kind"] for example in claims.values()}
    # every kind of the ClaimSpec union has a worked example
    union = get_args(get_args(ClaimSpec)[0])
    assert kinds == {get_args(m.model_fields["kind"].annotation)[0] for m in union}
    assert "best_of" in kinds


def test_the_examples_are_valid_bodies(document: dict[str, Any]) -> None:
    models: dict[tuple[str, str], Any] = {
        ("post", "/experiments"): TypeAdapter(ExperimentSpec),
        ("put", "/entities/{kind}/{name}"): TypeAdapter(EntityAttributes),
        ("post", "/experiments/{name}/results"): TypeAdapter(ResultBatch),
        ("post", "/claims"): TypeAdapter(ClaimSpec),
    }
    for (method, path), adapter in models.items():
        examples = _examples(document["paths"][path][method]["requestBody"], document)
        for example in examples:
            adapter.validate_python(example)
    assert len(CLAIM_EXAMPLES) == 8


def test_the_examples_run_end_to_end(client: TestClient) -> None:
    """DESIGN §10's flow, as /docs shows it: register, upsert, ingest (→ 1 inserted)."""
    (spec,) = ExperimentSpec.model_json_schema()["examples"]
    (entity,) = EntityAttributes.model_json_schema()["examples"]
    (batch,) = ResultBatch.model_json_schema()["examples"]
    assert client.post("/experiments", json=spec).status_code == 201
    assert client.put("/entities/morphology/ur5e", json=entity).status_code == 201
    answer = client.post(f"/experiments/{spec['name']}/results", json=batch)
    assert answer.status_code == 200 and answer.json() == {"inserted": 1, "duplicates": 0}


# --- unknown query parameters --------------------------------------------------------


def _unknown(answer: Any, *names: str) -> str:
    assert answer.status_code == 422, answer.text
    detail = answer.json()["detail"]
    assert [d["loc"] for d in detail] == [["query", n] for n in names]
    assert all(d["type"] == "extra_forbidden" for d in detail)
    for name, item in zip(names, detail, strict=True):
        assert repr(name) in item["msg"]
    message: str = detail[0]["msg"]
    return message


def test_an_unknown_query_parameter_is_a_422_naming_it(client: TestClient) -> None:
    (spec,) = ExperimentSpec.model_json_schema()["examples"]
    name = spec["name"]
    assert client.post("/experiments", json=spec).status_code == 201
    results = f"/experiments/{name}/results"

    message = _unknown(client.get(results, params={"limt": 5}), "limt")
    assert message.endswith("this route takes: after, format, limit, raw")
    assert client.get(results, params={"limit": 5, "format": "json"}).status_code == 200
    _unknown(client.get(results, params={"limit": 5, "sort": "x", "page": 2}), "sort", "page")

    assert "takes: none" in _unknown(client.get("/experiments", params={"all": 1}), "all")
    assert client.get("/experiments").status_code == 200
    _unknown(client.get(f"/experiments/{name}/units", params={"format": "csv"}), "format")
    _unknown(client.get("/healthz", params={"verbose": "1"}), "verbose")
    _unknown(client.get("/verdicts", params={"kind": "contrast"}), "kind")
    _unknown(client.get(f"/claims/{name}", params={"version": "1"}), "version")

    entity = {"attributes": {"class": "arm"}}
    _unknown(
        client.put("/entities/morphology/ur5e", params={"forse": "true"}, json=entity), "forse"
    )
    assert client.get("/entities/morphology").json() == []  # nothing was written
    assert (
        client.put("/entities/morphology/ur5e", params={"force": "true"}, json=entity).status_code
        == 201
    )
    claim = CLAIM_EXAMPLES["association"]["value"]
    _unknown(client.post("/claims", params={"dry_run": "1"}, json=claim), "dry_run")
    assert client.get("/claims").json() == []


class Filters(BaseModel):
    """A query parameter model (module level: the route's annotations are strings)."""

    model_config = ConfigDict(extra="forbid")
    experiment: str | None = None
    stale: bool | None = None


def test_query_parameter_models_declare_their_fields() -> None:
    app = FastAPI(dependencies=[Depends(reject_unknown_query)])

    @app.get("/filtered")
    def filtered(filters: Annotated[Filters, Query()]) -> dict[str, Any]:
        return filters.model_dump()

    with TestClient(app) as client:
        assert client.get("/filtered", params={"stale": "true"}).json()["stale"] is True
        message = _unknown(client.get("/filtered", params={"stael": "true"}), "stael")
        assert message.endswith("this route takes: experiment, stale")
