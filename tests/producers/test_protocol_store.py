"""Recording an experiment's protocol in the store, on SQLite and PostgreSQL: the first
one wins, even when two runs of different plans race for an empty experiment."""

from __future__ import annotations

import threading

import pytest
from fastapi.testclient import TestClient

from gate_service.db import experiments
from gate_service.db.engine import Database
from gate_service.errors import Conflict
from producers.protocol import plan_protocols
from producers.synthetic import PAIRWISE, SyntheticProducer
from schemas.experiments import ExperimentProtocol


@pytest.fixture(params=["sqlite", "postgres"])
def db_url(request: pytest.FixtureRequest) -> str:
    """Here both databases (the producers' conftest narrows the others to SQLite)."""
    name = "sqlite_url" if request.param == "sqlite" else "postgres_url"
    url: str = request.getfixturevalue(name)
    return url


def _protocols(plan: str) -> ExperimentProtocol:
    producer = SyntheticProducer()
    return plan_protocols(producer, plan, producer.work(plan))[PAIRWISE]


def _register(database: Database) -> None:
    spec = next(s for s in SyntheticProducer().experiments() if s.name == PAIRWISE)
    with database.session() as session:
        experiments.register(session, spec)


def test_two_runs_racing_for_an_empty_experiment_record_one_protocol(
    database: Database,
) -> None:
    _register(database)
    null, planted = _protocols("null"), _protocols("planted")
    outcomes: dict[str, object] = {}
    barrier = threading.Barrier(2)

    def record(name: str, protocol: ExperimentProtocol) -> None:
        barrier.wait()
        with database.session() as session:
            try:
                outcomes[name] = experiments.record_protocol(session, PAIRWISE, protocol)
            except Conflict as conflict:
                outcomes[name] = conflict

    threads = [
        threading.Thread(target=record, args=("null", null)),
        threading.Thread(target=record, args=("planted", planted)),
    ]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=60)
    conflicts = [name for name, got in outcomes.items() if isinstance(got, Conflict)]
    assert len(outcomes) == 2 and len(conflicts) == 1, outcomes
    winner = "planted" if conflicts == ["null"] else "null"
    with database.session() as session:
        info = experiments.get(session, PAIRWISE)
    assert info.protocol is not None and info.protocol.plan == winner


def test_the_info_route_shows_the_protocol(client: TestClient, database: Database) -> None:
    _register(database)
    assert client.get(f"/experiments/{PAIRWISE}").json()["protocol"] is None
    smoke = _protocols("smoke")
    put = client.put(f"/experiments/{PAIRWISE}/protocol", json=smoke.model_dump(mode="json"))
    assert put.status_code == 201, put.text
    shown = client.get(f"/experiments/{PAIRWISE}").json()["protocol"]
    assert shown == smoke.model_dump(mode="json")
    bad = {**smoke.model_dump(mode="json"), "hash": "md5:0"}
    assert client.put(f"/experiments/{PAIRWISE}/protocol", json=bad).status_code == 422
