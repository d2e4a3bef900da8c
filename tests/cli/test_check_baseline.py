"""``gate check --json / --compare / --stored`` against a real ``gate serve`` on loopback:
a baseline from the previous run's file or from GET /verdicts, the links to the claim
pages, the one-line errors before any claim is posted, and a lab's persistent server
read with a read token."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import httpx
import pytest

from gate_service.db import tokens
from gate_service.db.engine import Database
from producers.client import GateClient
from producers.runner import run_producer
from tests.cli.test_check import CLAIM, write
from tests.utils.paths import REPO
from tests.utils.server import LiveServer, start_server


@pytest.fixture
def db_url(sqlite_url: str) -> str:
    return sqlite_url


def _produce(url: str, tmp_path: Path, token: str | None = None) -> None:
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"pairwise": None, "diversity": None, "samebody": {"seeds": 10}}))
    with GateClient(url, token) as client:
        run_producer("synthetic", str(plan), client, workers=0, progress=False)


@pytest.fixture
def server(live_server: LiveServer, tmp_path: Path) -> LiveServer:
    _produce(live_server.url, tmp_path)
    return live_server


def gate(*args: str, token: str | None = None) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("GITHUB_STEP_SUMMARY", "GATE_TOKEN", "GATE_URL")}
    if token is not None:
        env["GATE_TOKEN"] = token
    return subprocess.run(
        [sys.executable, "-m", "gate_service.cli", *args],
        capture_output=True, text=True, cwd=REPO, env=env, timeout=300,
    )


KEPT = {**CLAIM, "name": "kept", "expect": "pass"}
FLIPS = {**CLAIM, "name": "flips", "expect": "pass"}
DROPPED = {**CLAIM, "name": "dropped", "expect": "pass"}
ADDED = {**CLAIM, "name": "added", "direction": "less", "expect": "fail"}


def _versions(url: str) -> dict[str, int]:
    answer = httpx.get(f"{url}/claims", timeout=30)
    assert answer.status_code == 200
    return {c["name"]: c["version"] for c in answer.json()}


def _ci(verdict: dict[str, Any]) -> str:
    low, high = verdict["ci"]
    return f"[{low:+.3f}, {high:+.3f}]"


def test_the_previous_runs_json_is_the_baseline(server: LiveServer, tmp_path: Path) -> None:
    base = tmp_path / "base.json"
    first = gate("check", str(write(tmp_path / "a.yaml", [KEPT, FLIPS, DROPPED])),
                 "--url", server.url, "--json", str(base))
    assert first.returncode == 0, first.stdout + first.stderr
    written = json.loads(base.read_text())
    assert [v["claim"] for v in written["verdicts"]] == ["kept", "flips", "dropped"]
    assert written["refused"] == [] and written["registered"] == []
    flipped = {**FLIPS, "direction": "less", "expect": "fail"}  # version 2, a fail
    md = tmp_path / "gate-check.md"
    second = gate("check", str(write(tmp_path / "b.yaml", [KEPT, flipped, ADDED])),
                  "--url", server.url, "--compare", str(base), "--markdown", str(md),
                  "--json", str(tmp_path / "this.json"), "--base-url", server.url)
    assert second.returncode == 0, second.stdout + second.stderr  # this run's verdicts decide
    this = {v["claim"]: v for v in json.loads((tmp_path / "this.json").read_text())["verdicts"]}
    before = {v["claim"]: v for v in written["verdicts"]}
    lines = md.read_text().splitlines()
    start = lines.index("#### Verdict changes")
    page = f"{server.url}/claims"
    assert lines[start - 2] == (
        f"Compared with `{base}`: 1 changed, 1 new, 1 removed, 1 unchanged."
    )
    assert lines[start + 2:start + 7] == [
        "| claim | base verdict → this verdict | base CI → this CI |",
        "|---|---|---|",
        f"| [flips]({page}/flips) | pass → fail | {_ci(before['flips'])} → {_ci(this['flips'])} |",
        f"| [added]({page}/added) | new → fail | — → {_ci(this['added'])} |",
        f"| [dropped]({page}/dropped) | pass → removed | {_ci(before['dropped'])} → — |",
    ]
    assert f"| [kept]({page}/kept) | pass | {_ci(before['kept'])} → {_ci(this['kept'])} |" in lines
    # every claim row of the full table links to its page, and the page is there
    table = lines[lines.index("<details><summary>All 3 claims of this run</summary>") + 2:]
    links = [row.split(" | ")[1] for row in table if row.startswith("| ") and "---" not in row][1:]
    assert links == [f"[{n}]({page}/{n})" for n in ("kept", "flips", "added")]
    for name in ("kept", "flips", "added", "dropped"):
        assert httpx.get(f"{page}/{name}", timeout=30).status_code == 200, name


def test_get_verdicts_is_a_baseline_too(server: LiveServer, tmp_path: Path) -> None:
    path = write(tmp_path / "a.yaml", [KEPT])
    assert gate("check", str(path), "--url", server.url).returncode == 0
    md = tmp_path / "gate-check.md"
    done = gate("check", str(path), "--url", server.url, "--compare", f"{server.url}/verdicts",
                "--markdown", str(md))
    assert done.returncode == 0, done.stderr
    lines = md.read_text().splitlines()
    assert f"Compared with `{server.url}/verdicts`: 0 changed, 0 new, 0 removed, 1 unchanged." in lines
    assert "No verdict changed." in lines


@pytest.mark.parametrize(
    ("source", "message"),
    [
        ("{tmp}/missing.json", "--compare {tmp}/missing.json: cannot read it: No such file or "
                               "directory"),
        ("{tmp}/bad.json", "--compare {tmp}/bad.json: not JSON (line 1, column 1: Expecting value)"),
        ("{url}/no-such-route", "--compare {url}/no-such-route: HTTP 404, expected 200"),
        ("{url}/healthz", '--compare {url}/healthz: expected the JSON of `gate check --json` or '
                          'GET /verdicts (an object with a "verdicts" list)'),
    ],
)
def test_a_bad_baseline_is_one_line_and_posts_nothing(
    server: LiveServer, tmp_path: Path, source: str, message: str
) -> None:
    (tmp_path / "bad.json").write_text("not json")
    path = write(tmp_path / "a.yaml", [KEPT])
    given = source.format(tmp=tmp_path, url=server.url)
    done = gate("check", str(path), "--url", server.url, "--compare", given,
                "--markdown", str(tmp_path / "m.md"))
    assert done.returncode == 2
    assert done.stderr == f"gate: error: {message.format(tmp=tmp_path, url=server.url)}\n"
    assert done.stdout == "" and _versions(server.url) == {}
    assert not (tmp_path / "m.md").exists()


def test_a_lab_server_is_read_with_a_read_token(database: Database, tmp_path: Path) -> None:
    """The lab's persistent service: an admin posted the claims; CI holds a read token,
    posts nothing, judges the stored verdicts and compares with GET /verdicts."""
    with database.session() as session:
        admin = tokens.create(session, "admin", "lab")
        read = tokens.create(session, "read", "ci")
    with start_server(database.url, tmp_path / "server.log") as lab:
        _produce(lab.url, tmp_path, admin)
        path = write(tmp_path / "claims.yaml", [KEPT, ADDED])
        posted = gate("check", str(path), "--url", lab.url, token=admin)
        assert posted.returncode == 0, posted.stderr
        refused = gate("check", str(path), "--url", lab.url, token=read)
        assert refused.returncode == 2 and "403" in refused.stderr  # a read token posts nothing
        md = tmp_path / "gate-check.md"
        done = gate("check", str(path), "--url", lab.url, "--stored", "--compare",
                    f"{lab.url}/verdicts", "--markdown", str(md), token=read)
        assert done.returncode == 0, done.stdout + done.stderr
        assert [line.split()[:3] for line in done.stdout.splitlines() if line[:1] != " "] == [
            ["ok", "kept", "pass"], ["ok", "added", "fail"],
        ]
        assert posted.stdout == done.stdout  # the same verdicts, read back
        assert "0 changed, 0 new, 0 removed, 2 unchanged." in md.read_text()
        # a spec the lab has not evaluated: one line, and still nothing posted
        changed = write(tmp_path / "changed.yaml", [{**KEPT, "n_boot": 2000}])
        missing = gate("check", str(changed), "--url", lab.url, "--stored", token=read)
        assert missing.returncode == 2
        assert missing.stderr == (
            "gate: error: claim kept: the service holds no current verdict for this spec (it is "
            "not registered, its latest version differs from the file, or its verdict is "
            "stale); an admin posts it with `gate check FILE` and an admin token\n"
        )
        with lab.client(read) as http:
            assert {c["name"]: c["version"] for c in http.get("/claims").json()} == {
                "kept": 1, "added": 1,
            }
        # the token goes only to the service's own origin: elsewhere the URL is fetched bare
        other = f"{lab.url.replace('127.0.0.1', 'localhost')}/verdicts"
        bare = gate("check", str(path), "--url", lab.url, "--stored", "--compare", other,
                    "--markdown", str(md), token=read)
        assert bare.returncode == 2
        assert bare.stderr == f"gate: error: --compare {other}: HTTP 401, expected 200\n"


def test_a_new_version_shows_which_fields_changed(server: LiveServer, tmp_path: Path) -> None:
    first = gate("check", str(write(tmp_path / "a.yaml", [KEPT])), "--url", server.url)
    assert first.returncode == 0 and "version" not in first.stdout  # version 1: nothing to diff
    again = gate("check", str(write(tmp_path / "a.yaml", [KEPT])), "--url", server.url)
    assert again.stdout == first.stdout  # the same spec: no new version, no diff
    changed = gate("check", str(write(tmp_path / "b.yaml", [{**KEPT, "expect": "fail"}])),
                   "--url", server.url)
    assert changed.returncode == 1  # the verdict is still pass
    lines = changed.stdout.splitlines()
    assert lines[0].startswith("FAIL kept") and lines[1] == (
        '     version 2 (was 1): expect: "pass" → "fail"'
    )
    both = gate("check", str(write(tmp_path / "c.yaml", [{**KEPT, "n_boot": 2000, "alpha": 0.01}])),
                "--url", server.url)
    assert both.stdout.splitlines()[1] == (
        "     version 3 (was 2): alpha: 0.05 → 0.01; expect: \"fail\" → \"pass\"; "
        "n_boot: 1000 → 2000"
    )
    assert _versions(server.url) == {"kept": 3}
