"""The README's promises, checked: its own-experiment snippet (Python and CLI) runs
against a real `gate serve`, and its coverage table matches paper.yaml and data/."""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
import yaml

from gate_service.db.engine import Database
from gate_service.db.migrate import upgrade
from tests.utils.paths import REPO
from tests.utils.server import LiveServer, start_server

README = (REPO / "README.md").read_text(encoding="utf-8")
PAPER = REPO / "gate_service" / "cli" / "claims" / "paper.yaml"


def section(title: str) -> str:
    start = README.index(f"## {title}\n")
    end = README.find("\n## ", start + 1)
    return README[start : end if end >= 0 else len(README)]


def blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", text, flags=re.S)


def fresh_server(folder: Path) -> LiveServer:
    url = f"sqlite:///{folder / 'gate.db'}"
    database = Database(url)
    upgrade(database.engine)
    database.dispose()
    return start_server(url, folder / "server.log")


def test_the_readme_is_a_front_door() -> None:
    assert len(README.splitlines()) <= 150
    assert "rows/s" not in README and "load average" not in README  # figures: docs/benchmarks.md
    commands = blocks(section("On a fresh machine"), "bash")[0]
    assert "bash .ci/run" in commands and "&& gate demo" in commands


def test_the_own_experiment_python_snippet_runs_against_a_real_server(tmp_path: Path) -> None:
    (snippet,) = blocks(section("Your own experiment"), "python")
    with fresh_server(tmp_path) as server:
        code = snippet.replace("http://127.0.0.1:8000", server.url)
        assert code != snippet
        done = subprocess.run(
            [sys.executable, "-c", code],
            capture_output=True,
            text=True,
            cwd=REPO,
            env=dict(os.environ),
            timeout=300,
        )
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == "inserted=36 duplicates=0"
    assert lines[1].startswith("pass - mean paired difference +0.")
    assert "passed=1" in lines[2]


def test_the_own_experiment_cli_runs_against_a_real_server(tmp_path: Path) -> None:
    """The CLI half, with the files the README describes: the same spec and claim."""
    (snippet,) = blocks(section("Your own experiment"), "python")
    tree = ast.parse(snippet)
    calls = {
        node.func.attr: ast.literal_eval(node.args[0])
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute)
        and node.func.attr in ("register", "claim")
    }
    (tmp_path / "my_experiment.yaml").write_text(yaml.safe_dump(calls["register"]))
    (tmp_path / "my_claims.yaml").write_text(yaml.safe_dump({"claims": [calls["claim"]]}))
    lines = ["task,seed,success_new,success_old"] + [
        f"task{t:02d},{s},{0.3 + 0.02 * t + 0.1 + 0.01 * (t % 3):.3f},{0.3 + 0.02 * t:.3f}"
        for t in range(12)
        for s in range(3)
    ]
    (tmp_path / "rows.csv").write_text("\n".join(lines) + "\n")
    (commands,) = blocks(section("Your own experiment"), "bash")
    with fresh_server(tmp_path) as server:
        env = {**os.environ, "GATE_URL": server.url}
        for command in commands.strip().splitlines():
            argv = command.split("#")[0].split()
            assert argv[0] == "gate"
            done = subprocess.run(
                [sys.executable, "-m", "gate_service.cli", *argv[1:]],
                capture_output=True,
                text=True,
                cwd=tmp_path,
                env=env,
                timeout=300,
            )
            assert done.returncode == 0, (command, done.stdout, done.stderr)
    assert "my-new-beats-old" in done.stdout and "pass" in done.stdout


def coverage_rows() -> list[tuple[str, int, int]]:
    table = section("The paper's claims on the committed data")
    rows = []
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 4 and cells[1].startswith("`embodiment."):
            rows.append((cells[1].strip("`"), int(cells[2]), int(cells[3])))
    return rows


def test_the_coverage_table_matches_paper_yaml_and_data() -> None:
    claims = yaml.safe_load(PAPER.read_text())["claims"]
    per_experiment = Counter(c["experiment"] for c in claims)
    rows = coverage_rows()
    assert {name: n for name, n, _ in rows} == dict(per_experiment)
    for name, _, n_rows in rows:
        path = REPO / "data" / f"{name}.csv"
        assert path.is_file(), path
        with path.open(encoding="utf-8") as handle:
            assert sum(1 for _ in handle) - 1 == n_rows, name


@pytest.mark.parametrize("link", re.findall(r"\]\(((?:docs|data)/[^)#]+)\)", README))
def test_every_local_link_exists(link: str) -> None:
    assert (REPO / link).exists(), link
