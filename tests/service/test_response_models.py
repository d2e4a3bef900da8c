"""/openapi.json says what every route returns: a response model for each 200/201, and
a description on every field of the claims, verdicts, results, keys and health bodies."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from gate_service.api.app import create_app
from gate_service.db.engine import Database
from gate_service.settings import Settings

#: routes whose bodies this project documents field by field
DOCUMENTED = {
    ("post", "/claims"),
    ("get", "/claims"),
    ("get", "/claims/{name}"),
    ("post", "/claims/{name}/evaluate"),
    ("get", "/verdicts"),
    ("get", "/experiments/{name}/results"),
    ("get", "/experiments/{name}/keys"),
    ("get", "/healthz"),
}


@pytest.fixture(scope="module")
def openapi(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Any]]:
    path: Path = tmp_path_factory.mktemp("openapi") / "gate.db"
    database = Database(f"sqlite:///{path}")
    yield create_app(Settings(database_url=database.url), database).openapi()
    database.dispose()


def _success(operation: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    return [(code, r) for code, r in operation["responses"].items() if code in ("200", "201")]


def _resolve(schema: dict[str, Any], document: dict[str, Any]) -> dict[str, Any]:
    while "$ref" in schema:
        name = schema["$ref"].rsplit("/", 1)[-1]
        schema = document["components"]["schemas"][name]
    return schema


def _is_described(schema: dict[str, Any], document: dict[str, Any]) -> bool:
    """A $ref to a component, an object with properties, or an array of either."""
    if schema.get("type") == "array":
        return _is_described(schema.get("items", {}), document)
    return "$ref" in schema or bool(schema.get("properties"))


def _operations(document: dict[str, Any]) -> Iterator[tuple[str, str, dict[str, Any]]]:
    for path, methods in document["paths"].items():
        for method, operation in methods.items():
            yield method, path, operation


def test_every_route_declares_what_it_returns(openapi: dict[str, Any]) -> None:
    missing = []
    seen = set()
    for method, path, operation in _operations(openapi):
        seen.add((method, path))
        responses = _success(operation)
        if not responses:
            missing.append(f"{method.upper()} {path}: no 200/201 response")
        for code, response in responses:
            schema = response.get("content", {}).get("application/json", {}).get("schema", {})
            if not _is_described(schema, openapi):
                missing.append(f"{method.upper()} {path} {code}: {schema!r}")
    assert not missing, "\n".join(missing)
    assert DOCUMENTED <= seen


def test_post_claims_declares_the_verdict_and_the_registration(openapi: dict[str, Any]) -> None:
    responses = openapi["paths"]["/claims"]["post"]["responses"]
    refs = {code: responses[code]["content"]["application/json"]["schema"] for code in ("200", "201")}
    assert refs == {
        "200": {"$ref": "#/components/schemas/Verdict"},
        "201": {"$ref": "#/components/schemas/Registration"},
    }
    results = openapi["paths"]["/experiments/{name}/results"]["get"]["responses"]["200"]
    assert set(results["content"]) == {"application/json", "text/csv"}


def _undescribed(
    schema: dict[str, Any], document: dict[str, Any], where: str, seen: set[str]
) -> Iterator[str]:
    if "$ref" in schema:
        name = schema["$ref"].rsplit("/", 1)[-1]
        if name in seen:
            return
        seen.add(name)
        where = name
    schema = _resolve(schema, document)
    for key in ("anyOf", "oneOf", "allOf", "prefixItems"):
        for option in schema.get(key, []):
            yield from _undescribed(option, document, where, seen)
    for key in ("items", "additionalProperties"):
        if isinstance(schema.get(key), dict):
            yield from _undescribed(schema[key], document, where, seen)
    for name, field in schema.get("properties", {}).items():
        if not field.get("description"):
            yield f"{where}.{name}"
        yield from _undescribed(field, document, f"{where}.{name}", seen)


def test_every_field_of_the_documented_bodies_has_a_description(openapi: dict[str, Any]) -> None:
    missing: list[str] = []
    seen: set[str] = set()
    for method, path, operation in _operations(openapi):
        if (method, path) not in DOCUMENTED:
            continue
        for _, response in _success(operation):
            for content in response["content"].values():
                missing += _undescribed(content["schema"], openapi, path, seen)
    assert {"Verdict", "Dashboard", "ClaimInfo", "Registration", "ResultsPage"} <= seen
    assert {"BeatsBaselineClaim", "StoredKeys", "Health", "FamilyAdjustment"} <= seen
    assert not missing, "fields without a description:\n" + "\n".join(sorted(set(missing)))
