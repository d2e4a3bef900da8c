"""Schemathesis over the whole API against a real ``gate serve``, open and with tokens.

Every operation of ``/openapi.json`` gets a bounded number of generated requests, valid
ones (positive) and invalid ones (negative), on a store seeded with experiments, their
rows, an entity and a claim, so the routes that name them reach their stores: at least
``2 * EXAMPLES`` (100) per operation that takes input in each of the two server modes,
200 to 440 over both, and the test fails if an operation got fewer. Checks:
no 5xx (``not_a_server_error``), and every answer matches the documented status codes,
content types and response schemas. Examples are derandomised (the same cases every
run, hypothesis's fixed seed) and not shrunk, so the cost is fixed, hence ``slow``.

Results bodies (issue 24, item 3): the documented ``ResultBatch`` holds any unit keys and
measures (``patternProperties``), so generated batches never fit an experiment and never
reached the ingest. `results_hint` writes the schema of one registered experiment's
batch (exactly its unit keys, measures with their types and bounds, covariates, the
replicate) into the document, and ``POST /experiments/{name}/results`` is run on it for
every seeded experiment shape, among them covariates without a replicate key (D1).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import httpx
import pytest
import requests
import schemathesis
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis.errors import Unsatisfiable
from schemathesis import GenerationMode
from schemathesis.checks import not_a_server_error
from schemathesis.errors import FailureGroup
from schemathesis.specs.openapi.checks import (
    content_type_conformance,
    response_schema_conformance,
    status_code_conformance,
)

from gate_service.db import tokens
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from tests.utils.factories import PAIRWISE, pair_rows
from tests.utils.server import LiveServer, start_server

pytestmark = pytest.mark.slow

#: Generated requests per operation and generation mode (positive, negative);
#: ``GATE_FUZZ_EXAMPLES=200`` runs a deeper search locally.
EXAMPLES = int(os.environ.get("GATE_FUZZ_EXAMPLES", "50"))
#: Generated batches per seeded experiment and mode, on its `results_hint` schema.
RESULTS_EXAMPLES = int(os.environ.get("GATE_FUZZ_RESULTS_EXAMPLES", "60"))
#: An experiment of the shape D1 was: covariates, and no replicate key.
NO_REPLICATE_COVARIATES: dict[str, Any] = {
    "name": "covariates.no-replicate.v1",
    "unit_keys": ["body"],
    "measures": {
        "success": {"type": "proportion", "trials": "episodes"},
        "episodes": {"type": "count"},
        "reward": {"type": "real"},
    },
    "covariates": {"family": "category", "legged": "bool", "mass": "real"},
}
SEEDED_EXPERIMENTS = (PAIRWISE, NO_REPLICATE_COVARIATES)
#: Cases sent per operation ("METHOD /path") in the current test, counted as they run.
CASES: dict[str, int] = {}
#: The least cases each operation that takes input gets in one server mode (issue 24:
#: a few hundred per operation over the two modes).
MIN_CASES = 2 * EXAMPLES
CHECKS = [
    not_a_server_error,
    status_code_conformance,
    content_type_conformance,
    response_schema_conformance,
]


def _seed(client: httpx.Client) -> None:
    """An experiment with rows, an entity and a claim, for the routes that read them."""
    for spec in SEEDED_EXPERIMENTS:
        assert client.post("/experiments", json=spec).status_code == 201
    entity = {"attributes": {"class": "arm", "features": {"dof": 6.0}}}
    assert client.put("/entities/morphology/ur5e", json=entity).status_code == 201
    rows = pair_rows(6, seeds=2)
    answer = client.post(f"/experiments/{PAIRWISE['name']}/results", json={"rows": rows})
    assert answer.status_code == 200, answer.text
    claim = {
        "name": "distance-law",
        "kind": "association",
        "experiment": PAIRWISE["name"],
        "outcome": "transfer_gain",
        "x": {"covariate": "distance"},
        "n_boot": 200,
    }
    answer = client.post("/claims", json=claim)
    assert answer.status_code in (200, 201), answer.text


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, str]]:
    """A migrated SQLite file and an admin token created in it (unused until a server
    is started with it: the open-mode server gets its own file)."""
    root = tmp_path_factory.mktemp("fuzz")
    url = f"sqlite:///{root / 'token.db'}"
    database = Database(url)
    upgrade(database.engine)
    with database.session() as session:
        token = tokens.create(session, "admin", "schemathesis")
        session.commit()
    database.dispose()
    yield url, token


def _server(database_url: str, log: Path) -> LiveServer:
    if database_url.startswith("sqlite:///") and not Path(database_url[10:]).exists():
        database = Database(database_url)
        upgrade(database.engine)
        database.dispose()
    return start_server(database_url, log)


#: Path parameters that name what `_seed` stored, so a second pass reaches the stores.
SEEDED = {
    "/experiments/{name}": {"name": PAIRWISE["name"]},
    "/entities/{kind}/{name}": {"kind": "morphology", "name": "ur5e"},
    "/entities/{kind}": {"kind": "morphology"},
    "/claims/{name}": {"name": "distance-law"},
}


def _seeded(path: str) -> dict[str, str] | None:
    for prefix, values in SEEDED.items():
        if path == prefix or path.startswith(prefix + "/"):
            return values
    return None


def _order(operation: Any) -> tuple[bool, bool, str]:
    """/tokens last (in open mode the first token created ends open mode), and deletes
    last of all (a revoked token ends the run's access)."""
    return (operation.path.startswith("/tokens"), operation.method == "delete", operation.label)


def _fuzz(server: LiveServer, headers: dict[str, str]) -> list[str]:
    """Run every operation's examples; the failures, one line each (with a curl)."""
    # the Host the server is bound to, as the open mode's rebinding check wants it
    headers = {**headers, "host": urlsplit(server.url).netloc}
    schema = schemathesis.openapi.from_url(f"{server.url}/openapi.json", headers=headers)
    session = requests.Session()
    operations = sorted((result.ok() for result in schema.get_all_operations()), key=_order)
    # first: the /tokens operations below end open mode (and a revoked token all access)
    failures: list[str] = _results(server, session, headers)
    for operation in operations:
        seeded = _seeded(operation.path)
        # invalid cases first: an operation that has nothing to make invalid (a query of
        # optional free strings) gets twice as many valid ones instead
        valid = EXAMPLES
        for mode in (GenerationMode.NEGATIVE, GenerationMode.POSITIVE):
            try:
                failures += _examples(server, session, headers, operation, mode, None, valid)
            except Unsatisfiable:
                valid = 2 * EXAMPLES
                continue
            # again on the stored names, invalid bodies only where there is a body
            if seeded and (mode is GenerationMode.POSITIVE or len(operation.body) > 0):
                failures += _examples(server, session, headers, operation, mode, seeded)
    covered = {operation.label for operation in operations}
    documented = _documented(server)
    assert covered == documented, f"not generated for: {sorted(documented - covered)}"
    print("cases per operation:", dict(sorted(CASES.items())))
    few = {
        label: n
        for label, n in CASES.items()
        if n < MIN_CASES and _takes_input(operations, label)
    }
    assert not few, f"fewer than {MIN_CASES} cases: {few}"
    return failures


def _takes_input(operations: list[Any], label: str) -> bool:
    """Whether the operation has a parameter or a body to generate."""
    operation = next(o for o in operations if o.label == label)
    return bool(len(operation.body) or any(True for _ in operation.iter_parameters()))


_MEASURE_SCHEMAS: dict[str, dict[str, Any]] = {
    "proportion": {"type": "number", "minimum": 0, "maximum": 1},
    "count": {"type": "integer", "minimum": 0, "maximum": 2**63 - 1},
    "real": {"type": "number"},
}
_COVARIATE_SCHEMAS: dict[str, dict[str, Any]] = {
    "real": {"type": "number"},
    "bool": {"type": "boolean"},
    "category": {"type": "string", "maxLength": 256},
}


def results_hint(spec: dict[str, Any]) -> dict[str, Any]:
    """The JSON Schema of a batch of ``spec``'s rows: what the experiment accepts."""
    trials = {m["trials"] for m in spec["measures"].values() if m.get("trials")}
    measures = {
        name: {**_MEASURE_SCHEMAS[m["type"]], **({"minimum": 1} if name in trials else {})}
        for name, m in spec["measures"].items()
    }
    covariates = {
        name: _COVARIATE_SCHEMAS[kind] for name, kind in spec.get("covariates", {}).items()
    }
    key = {"type": "string", "minLength": 1, "maxLength": 256}

    def closed(properties: dict[str, Any]) -> dict[str, Any]:
        return {
            "type": "object",
            "properties": properties,
            "required": sorted(properties),
            "additionalProperties": False,
        }

    row: dict[str, Any] = {
        "unit": closed({k: key for k in spec["unit_keys"]}),
        "measures": closed(measures),
        "producer": {"$ref": "#/components/schemas/ProducerInfo"},
    }
    if covariates:
        row["covariates"] = closed(covariates)
    if spec.get("replicate_key"):
        row["replicate"] = {"anyOf": [{"type": "integer", "minimum": 0, "maximum": 50}, key]}
    schema = closed(row)
    schema["required"] = [k for k in schema["required"] if k != "producer"]
    return closed({"rows": {"type": "array", "minItems": 1, "maxItems": 20, "items": schema}})


def _results(server: LiveServer, session: requests.Session, headers: dict[str, str]) -> list[str]:
    """``POST /experiments/{name}/results`` on each seeded experiment's own batch schema."""
    failures: list[str] = []
    for spec in SEEDED_EXPERIMENTS:
        document = httpx.get(f"{server.url}/openapi.json", timeout=30).json()
        document["components"]["schemas"]["ResultBatch"] = results_hint(spec)
        schema = schemathesis.openapi.from_dict(document)
        operation = schema["/experiments/{name}/results"]["POST"]
        for mode in (GenerationMode.POSITIVE, GenerationMode.NEGATIVE):
            failures += _examples(
                server, session, headers, operation, mode, {"name": spec["name"]},
                RESULTS_EXAMPLES,
            )  # fmt: skip
        stored = httpx.get(f"{server.url}/experiments/{spec['name']}", headers=headers)
        assert stored.json().get("n_rows", 0) > 0, f"{spec['name']}: {stored.text}"
    return failures


def _documented(server: LiveServer) -> set[str]:
    """Every operation /openapi.json lists, as "METHOD /path"."""
    document = httpx.get(f"{server.url}/openapi.json", timeout=30).json()
    return {
        f"{method.upper()} {path}"
        for path, item in document["paths"].items()
        for method in item
        if method in {"get", "put", "post", "delete", "patch"}
    }


def _examples(
    server: LiveServer,
    session: requests.Session,
    headers: dict[str, str],
    operation: Any,
    mode: GenerationMode,
    path_parameters: dict[str, str] | None,
    examples: int = EXAMPLES,
) -> list[str]:
    strategy = operation.as_strategy(generation_mode=mode, path_parameters=path_parameters)
    seen: list[str] = []

    @given(case=strategy)
    @settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        database=None,
        phases=[Phase.explicit, Phase.generate],
        suppress_health_check=list(HealthCheck),
    )
    def run(case: Any) -> None:
        CASES[operation.label] = CASES.get(operation.label, 0) + 1
        try:
            case.call_and_validate(
                base_url=server.url, session=session, headers=headers, checks=CHECKS
            )
        except (FailureGroup, AssertionError) as error:  # collected, reported together
            first = str(error).strip().splitlines()[:8]
            seen.append(
                f"{operation.label} [{mode.value}]: {' | '.join(first)}\n"
                f"    {case.as_curl_command(headers=headers, base_url=server.url)}"
            )

    try:
        run()
    except Unsatisfiable:
        # nothing to make invalid (e.g. GET /healthz takes no input): the caller decides
        assert mode is GenerationMode.NEGATIVE, operation.label
        raise
    return seen[:3]


def test_schemathesis_open_mode(tmp_path: Path) -> None:
    CASES.clear()
    with _server(f"sqlite:///{tmp_path / 'open.db'}", tmp_path / "open.log") as server:
        with server.client() as client:
            _seed(client)
        failures = _fuzz(server, {})
    assert not failures, "\n".join(failures)


def test_schemathesis_token_mode(store: tuple[str, str], tmp_path: Path) -> None:
    url, token = store
    CASES.clear()
    headers = {"authorization": f"Bearer {token}"}
    with _server(url, tmp_path / "token.log") as server:
        with server.client(token) as client:
            _seed(client)
        failures = _fuzz(server, headers)
    assert not failures, "\n".join(failures)
