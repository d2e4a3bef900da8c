"""Claims cannot starve the service: a bounded pool, a queue that answers 503, a time
limit, and an up-front refusal of a claim whose estimated cost is over that limit."""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
from fastapi.testclient import TestClient

from benchmarks.store_scale import MEASURED, add_experiment, claim, experiment
from gate_service.api.app import create_app
from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from gate_service.settings import Settings
from gate_service.verdicts import board, service
from gate_service.verdicts.pool import EvaluationPool, TimedOut
from gate_service.verdicts.service import CLAIM
from tests.utils.server import start_server


@pytest.fixture
def store_url(tmp_path: Path) -> Iterator[str]:
    url = f"sqlite:///{tmp_path / 'limits.db'}"
    database = Database(url)
    upgrade(database.engine)
    add_experiment(database, MEASURED, np.random.default_rng(0))
    database.dispose()
    yield url


def heavy(name: str, n_boot: int = 100_000) -> dict[str, Any]:
    """A claim on the 40-unit experiment that takes a worker about a second."""
    spec = claim(name, MEASURED, n_boot)
    spec.update(kind="association", x={"covariate": "distance"}, direction="negative")
    for field in ("predictor", "baselines"):
        spec.pop(field)
    return spec


def forest(name: str) -> dict[str, Any]:
    """Random forest under leave-one-unit-out: 4 models x 40 folds of 100 trees each."""
    spec = claim(name, MEASURED, 10_000)
    spec["predictor"] = {
        "model": "random_forest",
        "features": "pair_difference",
        "cv": "leave_one_unit_out",
    }
    return spec


# ---------------------------------------------------------------- refused up front


def test_a_claim_estimated_over_the_limit_is_refused_with_its_cost(store_url: str) -> None:
    settings = Settings(database_url=store_url, claim_time_limit_s=5)
    database = Database(store_url)
    with TestClient(create_app(settings, database)) as client:
        answer = client.post("/claims", json=forest("too-costly"))
        assert answer.status_code == 422, answer.text
        detail = answer.json()["detail"]
        assert "estimated cost is" in detail and "over the time limit of 5 s" in detail
        assert "40 random_forest fits on 39 units x 13 features" in detail
        assert client.get("/claims").json() == []  # nothing stored
    database.dispose()


def test_the_impossible_spec_of_issue_10_is_estimated_far_over_the_default_limit() -> None:
    """Random forest, leave-one-unit-out, 812 units, 10,000 draws (it ran 22 minutes)."""
    from calibration.data import claim_data, claim_spec
    from gate_service.claims.cost import estimate

    rng = np.random.default_rng(0)
    bodies = [f"b{i}" for i in range(29)]
    entities = {
        "scale_body": {
            b: {"features": {f"f{k}": float(rng.normal()) for k in range(13)}} for b in bodies
        }
    }
    rows = [
        (
            {"source": s, "target": t},
            0,
            {"transfer_gain": 0.0, "success_scratch": 0.5},
            {"distance": 1.0},
        )
        for s in bodies
        for t in bodies
        if s != t
    ]
    data = claim_data(experiment("paper.pairs.v1"), rows, entities)
    spec = claim_spec(**{**forest("paper"), "experiment": "paper.pairs.v1"})
    cost = estimate(spec, data)
    assert data.table.n_units == 812 and cost.fits == 4 * 812
    assert cost.seconds > 1_000 > Settings().claim_time_limit_s


# ---------------------------------------------------------------- the time limit


def test_an_evaluation_past_the_time_limit_is_inconclusive_and_not_stored(
    store_url: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    database = Database(store_url)
    pool = EvaluationPool(workers=1, queue=0, time_limit_s=1.0)
    try:
        spec = CLAIM.validate_python(forest("stopped"))
        # what the estimate missed (here: told the claim is free) the wall clock stops
        from gate_service.claims import cost

        monkeypatch.setattr(cost, "estimate", lambda *_: cost.Cost(0.0, 0, "free"))
        started = time.monotonic()
        verdict = service.submit(database, spec, pool)
        assert time.monotonic() - started < 60  # the worker was stopped, not waited for
        assert verdict.verdict == "inconclusive"
        assert "stopped at the time limit of 1 s" in verdict.reason
        assert "not stored" in verdict.reason
        shown = board.dashboard(database)
        assert shown.verdicts == () and shown.summary.unevaluated == ("stopped",)
        # the next claim gets a fresh worker and a real verdict
        quick = service.submit(database, CLAIM.validate_python(heavy("quick", 1000)), pool)
        assert quick.verdict in ("pass", "fail")
        assert service.submit(database, CLAIM.validate_python(heavy("quick", 1000))) == (
            quick
        )
    finally:
        pool.close()
        database.dispose()


def test_the_pool_stops_a_worker_at_the_limit_and_reports_it(store_url: str) -> None:
    database = Database(store_url)
    pool = EvaluationPool(workers=1, queue=0, time_limit_s=0.5)
    try:
        spec = CLAIM.validate_python(forest("direct"))
        data = service.read_snapshot(database, spec).data
        assert pool.evaluate(spec, data) == TimedOut(0.5)
    finally:
        pool.close()
        database.dispose()


def test_the_histogram_draws_come_through_the_pool_under_its_limit(
    store_url: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``GET /claims/{name}/bootstrap.svg``'s evaluation runs in a worker like a claim's:
    the same draws as in process, and stopped (503, nothing cached) at the time limit."""
    from gate_service.claims import cost
    from gate_service.web import views
    from gate_service.web.distribution import Draws, DrawsStopped, recompute

    database = Database(store_url)
    spec = CLAIM.validate_python(heavy("drawn", 2_000))
    verdict = service.submit(database, spec)
    data = service.read_snapshot(database, spec).data
    here = service.replay_bootstraps(spec, data)
    pool = EvaluationPool(workers=1, queue=0, time_limit_s=120)
    try:
        there = service.replay_bootstraps(spec, data, pool)
        assert not isinstance(here, TimedOut) and not isinstance(there, TimedOut)
        assert [w for w, _ in there] == [w for w, _ in here] and len(here) >= 1
        for (_, mine), (_, theirs) in zip(here, there, strict=True):
            assert np.array_equal(mine.distribution, theirs.distribution, equal_nan=True)
        draws = recompute(database, spec, verdict, pool)
        assert isinstance(draws, Draws) and draws.distribution.shape == (2_000,)
        assert verdict.ci is not None and verdict.ci in [r.ci for _, r in there]
    finally:
        pool.close()
    heavier = CLAIM.validate_python(heavy("drawn-slowly"))
    slow_verdict = service.submit(database, heavier)
    monkeypatch.setattr(cost, "estimate", lambda *_: cost.Cost(0.0, 0, "free"))
    slow = EvaluationPool(workers=1, queue=0, time_limit_s=0.05)
    try:
        views.HISTOGRAM_CACHE.clear()
        with pytest.raises(DrawsStopped, match="stopped at the time limit of 0.05 s"):
            views.histogram(database, heavier, slow_verdict, slow)
        assert len(views.HISTOGRAM_CACHE) == 0  # a stopped recomputation is not an answer
    finally:
        slow.close()
        database.dispose()


# ---------------------------------------------------------------- against a real server


def _post(url: str, body: dict[str, Any], out: list[httpx.Response]) -> None:
    with httpx.Client(base_url=url, timeout=600) as client:
        out.append(client.post("/claims", json=body))


#: Posts every claim of a JSON list read on stdin at once, one thread each, and prints
#: their status codes: run as its own process, so that the posters' work (45 clients, JSON,
#: sockets) is not timed as the latency of the reads measured beside them.
POSTER = """
import json, sys, threading, httpx
bodies = json.load(sys.stdin)
clients = [httpx.Client(base_url=sys.argv[1], timeout=600) for _ in bodies]
codes = [None] * len(bodies)
def post(i):
    codes[i] = clients[i].post("/claims", json=bodies[i]).status_code
threads = [threading.Thread(target=post, args=(i,)) for i in range(len(bodies))]
print("ready", flush=True)
for t in threads: t.start()
for t in threads: t.join()
print(json.dumps(codes), flush=True)
"""


def test_a_full_queue_answers_503_with_retry_after(store_url: str, tmp_path: Path) -> None:
    env = {"GATE_CLAIM_WORKERS": "1", "GATE_CLAIM_QUEUE": "1"}
    with start_server(store_url, tmp_path / "gate.log", **env) as server:
        answers: list[httpx.Response] = []
        threads = [
            threading.Thread(target=_post, args=(server.url, heavy(f"h{i}"), answers))
            for i in range(5)
        ]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(timeout=300)
        codes = sorted(a.status_code for a in answers)
        assert len(codes) == 5 and 200 in codes and 503 in codes, codes
        busy = [a for a in answers if a.status_code == 503]
        assert all(int(a.headers["retry-after"]) >= 1 for a in busy)
        assert all("GATE_CLAIM_QUEUE" in a.json()["detail"] for a in busy)
        # at most one running and one waiting: two were admitted at the first moment
        assert codes.count(200) >= 2


def _sample(client: httpx.Client, latencies: list[float]) -> None:
    for path in ("/healthz", f"/experiments/{MEASURED}", "/verdicts", "/claims"):
        started = time.perf_counter()
        assert client.get(path).status_code == 200, path
        latencies.append(time.perf_counter() - started)
    time.sleep(0.02)


def _p99(latencies: list[float]) -> float:
    return statistics.quantiles(latencies, n=100)[98]


@pytest.mark.slow
def test_health_and_reads_stay_fast_while_45_heavy_claims_run(
    store_url: str, tmp_path: Path
) -> None:
    """p99 of /healthz and three reads under 100 ms while 45 heavy claims are evaluated.

    The bound is 100 ms plus twice the p99 of the same reads on the idle server just
    before: on a quiet machine (idle p99 of a few ms) that is about the goal, and on a
    shared, overloaded one it does not fail for what the machine does anyway, while
    reads held up behind evaluations (seconds, as when they ran in the server's own
    threads) still fail it.
    """
    env = {"GATE_CLAIM_WORKERS": "2", "GATE_CLAIM_QUEUE": "64"}
    with start_server(store_url, tmp_path / "gate.log", **env) as server:
        with httpx.Client(base_url=server.url, timeout=60) as client:
            assert client.post("/claims", json=heavy("warm-up", 1000)).status_code == 200
            idle: list[float] = []
            for _ in range(50):
                _sample(client, idle)
            poster = subprocess.Popen(
                [sys.executable, "-c", POSTER, server.url],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
            )
            assert poster.stdin is not None and poster.stdout is not None
            poster.stdin.write(json.dumps([heavy(f"heavy-{i}") for i in range(45)]))
            poster.stdin.close()
            assert poster.stdout.readline().strip() == "ready"
            loaded: list[float] = []
            while poster.poll() is None:
                _sample(client, loaded)
            codes = json.loads(poster.stdout.read())
        assert codes == [200] * 45, codes
        assert len(loaded) >= 100, f"only {len(loaded)} reads while the claims ran"
        bound = 0.100 + 2 * _p99(idle)
        print(
            f"reads: idle p99 {1000 * _p99(idle):.1f} ms, p99 while 45 claims ran "
            f"{1000 * _p99(loaded):.1f} ms over {len(loaded)} reads (bound {1000 * bound:.0f} ms)"
        )
        assert _p99(loaded) < bound, (
            f"p99 of {len(loaded)} reads while 45 heavy claims ran: {1000 * _p99(loaded):.0f} ms "
            f"(median {1000 * statistics.median(loaded):.1f} ms), over {1000 * bound:.0f} ms "
            f"(100 ms + 2 x the idle p99 of {1000 * _p99(idle):.0f} ms)"
        )
