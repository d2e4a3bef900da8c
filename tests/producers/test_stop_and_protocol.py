"""``gate produce`` stops cleanly, never mixes protocols, runs on producer tokens, and
shows an ETA only once it means something (issue 10 item 7), against a real server."""

from __future__ import annotations

import io
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from gate_service.db import tokens
from gate_service.db.engine import Database
from producers.executors import PhaseBoard
from producers.protocol import plan_protocols
from producers.runner import Progress, SetupLine, phase_status
from producers.synthetic import PAIRWISE, SAMEBODY, SyntheticProducer
from tests.utils.paths import REPO
from tests.utils.server import LiveServer, wait_until


def produce(url: str, *extra: str, token: str | None = None) -> subprocess.CompletedProcess[str]:
    auth = ["--token", token] if token else []
    return subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "produce", "synthetic", "--url", url]
        + auth
        + list(extra),
        capture_output=True,
        text=True,
        timeout=300,
        cwd=REPO,
        env=dict(os.environ),
    )


def total_rows(url: str) -> int:
    infos = httpx.get(f"{url}/experiments", timeout=30).json()
    return sum(int(info["n_rows"]) for info in infos)


def paced_plan(tmp_path: Path, pace_s: float) -> Path:
    path = tmp_path / f"null-paced-{pace_s}.json"
    path.write_text(json.dumps({"base": "null", "pace_s": pace_s}))
    return path


@pytest.mark.parametrize(
    ("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["int", "term"]
)
def test_a_signal_posts_every_finished_item_and_says_so(
    live_server: LiveServer, tmp_path: Path, signum: int, status: int
) -> None:
    # Batches of 100,000 rows and a 0.05 s pace: only the 5-second time flush posts during
    # the run, so when the signal comes, finished items sit in the buffer. Before the
    # fix they were lost ("16 done, 11 stored") and nothing was printed.
    plan = paced_plan(tmp_path, 0.05)
    items = SyntheticProducer().work(str(plan))
    command = [
        sys.executable, "-m", "gate_service.cli", "produce", "synthetic",
        "--plan", str(plan), "--url", live_server.url,
        "--workers", "2", "--batch-rows", "100000", "--quiet",
    ]  # fmt: skip
    process = subprocess.Popen(
        command,
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        seen = wait_until(
            lambda: total_rows(live_server.url),
            120,
            message="the run's first time flush",
            ignore=(httpx.HTTPError, KeyError),
        )
        if signum == signal.SIGINT:  # Ctrl-C at a terminal: the whole process group
            os.killpg(process.pid, signum)
        else:  # a service manager's or a container runtime's stop: the process only
            process.send_signal(signum)
        signalled = time.monotonic()
        out, err = process.communicate(timeout=30)
        took = time.monotonic() - signalled
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == status, err
    assert took < 10, f"the interrupted run took {took:.1f} s to end"
    assert "Traceback" not in err, err
    found = re.search(r"interrupted: (\d+) items stored; run again to resume", out)
    assert found is not None, (out, err)
    stored = int(found[1])
    # every item it says it stored is stored, and nothing more: one row per item
    assert total_rows(live_server.url) == stored >= seen
    assert 0 < stored < len(items)
    assert f"{signal.Signals(signum).name}: stopping" in err

    # the pace changes no row, so the unpaced plan is the same protocol and resumes it
    resumed = produce(live_server.url, "--plan", "null", "--workers", "2", "--quiet")
    assert resumed.returncode == 0, resumed.stderr
    rest = len(items) - stored
    assert f"{rest} items run, {stored} skipped (already stored)" in resumed.stdout
    assert f"({rest} inserted, 0 duplicates)" in resumed.stdout
    assert total_rows(live_server.url) == len(items)


def test_a_plan_of_another_protocol_is_refused_and_changes_nothing(
    live_server: LiveServer,
) -> None:
    first = produce(live_server.url, "--plan", "smoke", "--quiet")
    assert first.returncode == 0, first.stderr
    before = httpx.get(f"{live_server.url}/experiments/{PAIRWISE}/results").json()["rows"]

    # before the fix: "0 items run, 114 skipped", and claims scored the other plan's rows
    other = produce(live_server.url, "--plan", "planted", "--quiet")
    assert other.returncode == 2
    assert other.stderr.count("\n") == 1, other.stderr
    assert "holds rows of another protocol: synthetic plan 'smoke'" in other.stderr
    assert "not synthetic plan 'planted'" in other.stderr and "never mix" in other.stderr
    assert "items run" not in other.stdout
    after = httpx.get(f"{live_server.url}/experiments/{PAIRWISE}/results").json()["rows"]
    assert after == before
    info = httpx.get(f"{live_server.url}/experiments/{PAIRWISE}").json()
    assert info["protocol"]["plan"] == "smoke" and info["protocol"]["producer"] == "synthetic"
    # refused before anything was recorded: no experiment took the other protocol
    for experiment in httpx.get(f"{live_server.url}/experiments").json():
        assert experiment["protocol"]["plan"] == "smoke", experiment

    # the same plan again (or a file equal to it) is the same protocol: it resumes
    again = produce(live_server.url, "--plan", "smoke", "--quiet")
    assert again.returncode == 0 and "0 items run, 114 skipped" in again.stdout


def test_protocol_route_records_confirms_and_refuses(live_server: LiveServer) -> None:
    producer = SyntheticProducer()
    http = live_server.client()
    for spec in producer.experiments():
        http.post("/experiments", json=spec.model_dump(mode="json")).raise_for_status()
    smoke = plan_protocols(producer, "smoke", producer.work("smoke"))[SAMEBODY]
    null = plan_protocols(producer, "null", producer.work("null"))[SAMEBODY]
    assert smoke.hash != null.hash
    path = f"/experiments/{SAMEBODY}/protocol"
    recorded = http.put(path, json=smoke.model_dump(mode="json"))
    assert recorded.status_code == 201 and recorded.json()["recorded"] is True
    relabelled = smoke.model_copy(update={"plan": "a-file-equal-to-smoke.json"})
    same = http.put(path, json=relabelled.model_dump(mode="json"))
    assert same.status_code == 200 and same.json()["protocol"]["plan"] == "smoke"
    refused = http.put(path, json=null.model_dump(mode="json"))
    assert refused.status_code == 409 and "another protocol" in refused.json()["detail"]
    missing = http.put("/experiments/nope/protocol", json=smoke.model_dump(mode="json"))
    assert missing.status_code == 404

    # rows stored without a protocol (imported, or from before protocols were recorded)
    other = PAIRWISE
    pairwise = plan_protocols(producer, "smoke", producer.work("smoke"))[other]
    first = producer.work("smoke")[0]
    posted = http.post(
        f"/experiments/{other}/results",
        json={"rows": [producer.run(first)[0].model_dump(mode="json", exclude_none=True)]},
    )
    assert posted.status_code == 200, posted.text
    unknown = http.put(f"/experiments/{other}/protocol", json=pairwise.model_dump(mode="json"))
    assert unknown.status_code == 409
    assert "1 rows whose protocol was never recorded" in unknown.json()["detail"]


def test_embodiment_budgets_and_bodies_are_protocols(tmp_path: Path) -> None:
    pytest.importorskip("mujoco")
    from producers.embodiment import EmbodimentProducer
    from producers.embodiment.producer import EXPERT, LOO
    from producers.embodiment.producer import PAIRWISE as EMB_PAIRWISE

    producer = EmbodimentProducer()
    smoke, full = producer.protocol("smoke"), producer.protocol("full")
    for experiment in (EXPERT, EMB_PAIRWISE, LOO):
        assert smoke[experiment] != full[experiment], experiment
        assert smoke[experiment]["task"] == "reach.v1"
    # a pair's row does not depend on the plan's other bodies; leave-one-out's does
    wider = {
        "bodies": ["robotstudio_so101", "ufactory_lite6", "spot", "unitree_h1", "go2"],
        "experiments": {"pairwise": {"seeds": [0]}, "loo": {"seeds": [0]}},
        "budget": "smoke",
    }
    (tmp_path / "wider.json").write_text(json.dumps(wider))
    hashes = {}
    for name, plan in (("smoke", "smoke"), ("wider", str(tmp_path / "wider.json"))):
        items = producer.work(plan)
        hashes[name] = {e: p.hash for e, p in plan_protocols(producer, plan, items).items()}
    assert hashes["smoke"][EMB_PAIRWISE] == hashes["wider"][EMB_PAIRWISE]
    assert hashes["smoke"][LOO] != hashes["wider"][LOO]


def test_a_producer_token_runs_against_experiments_an_admin_registered(
    live_server: LiveServer, database: Database
) -> None:
    with database.session() as session:
        admin = tokens.create(session, "admin", "test-admin")
        producer = tokens.create(session, "producer", "test-producer")
    # a producer may not register a new experiment: that is the admin's (documented) step
    refused = produce(live_server.url, "--plan", "smoke", "--quiet", token=producer)
    assert refused.returncode == 2 and refused.stderr.count("\n") == 1, refused.stderr
    assert "is not registered yet, and registering one needs an admin token" in refused.stderr
    assert "--register-only" in refused.stderr
    registered = produce(live_server.url, "--plan", "smoke", "--register-only", token=admin)
    assert registered.returncode == 0, registered.stderr

    # before the fix: 403 "needs role 'admin'" on the re-registration of each experiment
    done = produce(live_server.url, "--plan", "smoke", "--quiet", token=producer)
    assert done.returncode == 0, done.stderr
    assert "114 items run, 0 skipped" in done.stdout
    reader = httpx.Client(base_url=live_server.url, headers={"authorization": f"Bearer {admin}"})
    with reader:
        info = reader.get(f"/experiments/{PAIRWISE}").json()
    assert info["n_rows"] == 60 and info["protocol"]["plan"] == "smoke"


def test_eta_waits_for_a_few_items_and_is_smoothed() -> None:
    now = [0.0]
    stream = io.StringIO()
    bar = Progress(100, "job", stream=stream, clock=lambda: now[0], eta_after=5)
    # worker start-up: the first item takes 30 s, then one item every 0.1 s
    now[0] = 30.0
    bar.update(1, 1)
    assert bar.eta(now[0]) is None
    for _ in range(3):
        now[0] += 0.1
        bar.update(1, 1)
    bar.tick()  # a line (not on a terminal, items draw none between the ticks)
    assert bar.eta(now[0]) is None and "ETA --:--" in stream.getvalue()  # 4 items: too few
    for _ in range(16):
        now[0] += 0.1
        bar.update(1, 1)
    eta = bar.eta(now[0])
    # 80 items left at 0.1 s each: 8 s, not the 30 s start-up spread over 20 items (120 s)
    assert eta is not None and 6.0 < eta < 10.0, eta
    # one slow item moves a smoothed ETA only part of the way
    now[0] += 5.0
    bar.update(1, 1)
    slow = bar.eta(now[0])
    assert slow is not None and slow < 79 * 5.0 * 0.5, slow


def test_eta_once_one_item_is_done_and_the_last_line_once() -> None:
    now = [0.0]
    stream = io.StringIO()
    bar = Progress(10, "job", stream=stream, clock=lambda: now[0])
    bar.tick("starting 2 worker processes")
    assert bar.eta(now[0]) is None
    now[0] = 30.0
    bar.update(1, 2)
    # one item in 30 s (start-up included): 9 left at 30 s each
    assert bar.eta(now[0]) == 270.0
    now[0] = 35.0
    bar.tick()
    lines = stream.getvalue().splitlines()
    assert lines == [
        "job [........................] 0/10 items, 0 rows, elapsed 0:00:00, ETA --:-- "
        "| starting 2 worker processes",
        "job [##......................] 1/10 items, 2 rows, elapsed 0:00:35, ETA 0:04:30",
    ]
    for _ in range(9):
        now[0] += 1.0
        bar.update(1, 1)
    now[0] += 5.0
    bar.tick()  # the ticker goes on until the run ends: nothing after the last line
    lines = stream.getvalue().splitlines()
    assert len(lines) == 3 and lines[-1].startswith("job [####") and "10/10 items" in lines[-1]


def test_the_bar_ticks_on_its_own_with_the_running_items_phases() -> None:
    stream = io.StringIO()
    board = PhaseBoard()
    board.note(101, "a\u2192b #0", "transfer", time.time() - 12.0)
    board.note(102, "c\u2192d #1", "demos", time.time() - 3.0)
    bar = Progress(4, "job", stream=stream, tick_s=0.05, status=phase_status(board))
    with bar.ticking():
        deadline = time.monotonic() + 30
        while stream.getvalue().count("\n") < 3 and time.monotonic() < deadline:
            time.sleep(0.01)
    lines = stream.getvalue().splitlines()
    assert len(lines) >= 3  # no item finished: every line is a tick
    assert all("0/4 items" in line for line in lines)
    assert re.search(r"\| a\u2192b #0: transfer 1[2-9] s; c\u2192d #1: demos [3-9] s$", lines[0])


def test_the_setup_line_ticks_before_the_items_and_never_before_a_quick_error() -> None:
    quick = io.StringIO()
    line = SetupLine("job", quick, first_s=30.0)
    line.phase = "loading producer x"
    line.start()
    line.stop()  # e.g. an unknown plan: its error line must stay the only line
    assert quick.getvalue() == ""
    loading = io.StringIO()  # not a terminal: no line while the producer loads
    line = SetupLine("job", loading, first_s=0.01, tick_s=0.01)
    line.start(terminal_only=True)
    time.sleep(0.2)
    line.stop()
    assert loading.getvalue() == ""

    slow = io.StringIO()
    line = SetupLine("job", slow, first_s=0.05, tick_s=0.05)
    line.phase = "loading producer embodiment"
    line.start()
    deadline = time.monotonic() + 30
    while slow.getvalue().count("\n") < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    line.phase = "registering experiments and entities"
    while "registering" not in slow.getvalue() and time.monotonic() < deadline:
        time.sleep(0.01)
    line.stop()
    drawn = slow.getvalue()
    lines = drawn.splitlines()
    assert lines[0].startswith("job: loading producer embodiment, elapsed 0:00:0"), lines
    assert lines[-1].startswith("job: registering experiments and entities, elapsed"), lines
    time.sleep(0.2)
    assert slow.getvalue() == drawn  # nothing after stop
