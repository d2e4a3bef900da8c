"""The example CI job, ``.github/workflows/gate.yml``: what it installs and runs.

The YAML is loaded and its steps checked by what they must do (install without the
``sim`` extra, a bounded health wait, the step summary, the PR comment with its hidden
marker, the base branch's verdicts for `--compare`; the lab example read with a read token),
and then the job's own command lines (the health wait, the producer, the baseline and the
check) are run against a real ``gate serve`` with every module of the package's extras
blocked, as on a runner that installed the package without extras.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import pytest
import yaml

from gate_service.cli import SIM_MODULES
from gate_service.cli.check_report import MARKER
from gate_service.db.engine import Database
from tests.cli.test_check_report import parse_table
from tests.utils.paths import REPO
from tests.utils.server import start_server

WORKFLOW = REPO / ".github" / "workflows" / "gate.yml"
LAB_WORKFLOW = REPO / "examples" / "github" / "gate-lab.yml"
#: top-level modules of the `test` extra, also absent on a runner that installs no extras
TEST_MODULES = frozenset(
    {"pytest", "_pytest", "pytest_timeout", "hypothesis", "statsmodels", "playwright", "mypy"}
)
BLOCKER = '''
import sys

BLOCKED = {blocked!r}


class _NoExtras:
    """Imports of the extras' modules fail, as where only the base dependencies exist."""

    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {{name!r}} (extra not installed)", name=name)
        return None


sys.meta_path.insert(0, _NoExtras())
'''


@pytest.fixture
def db_url(sqlite_url: str) -> str:
    return sqlite_url


def workflow() -> dict[str, Any]:
    data: dict[str, Any] = yaml.safe_load(WORKFLOW.read_text())
    return data


def steps() -> list[dict[str, Any]]:
    return list(workflow()["jobs"]["gate"]["steps"])


def step_running(command: str) -> dict[str, Any]:
    """The one step whose `run` holds `command`."""
    found = [s for s in steps() if command in str(s.get("run", ""))]
    assert len(found) == 1, f"{len(found)} steps run {command!r}"
    return found[0]


def command_lines(step: dict[str, Any]) -> list[str]:
    return [line.strip() for line in str(step.get("run", "")).splitlines() if line.strip()]


def test_the_workflow_triggers_on_pushes_and_pull_requests() -> None:
    data = workflow()
    triggers = data.get("on", data.get(True))  # YAML 1.1 reads a bare `on` as true
    assert set(triggers) == {"push", "pull_request"}
    assert data["permissions"]["pull-requests"] == "write"  # for the PR comment
    assert data["permissions"]["actions"] == "read"  # for the base branch's artifact


def test_it_installs_the_package_without_the_sim_extra() -> None:
    extras = tomllib.loads((REPO / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]
    assert "sim" in extras  # the extra the synthetic producer does not need
    installs = [
        line for s in steps() for line in command_lines(s) if line.startswith("pip install")
    ]
    assert len(installs) == 1, installs
    targets = [arg for arg in shlex.split(installs[0])[2:] if not arg.startswith("-")]
    assert targets == ["."], installs[0]  # the checkout, no [extras]
    assert "sim" not in installs[0]


def test_it_waits_for_the_service_with_a_deadline_and_fails_otherwise() -> None:
    step = step_running("gate serve")
    lines = command_lines(step)
    assert lines[0].startswith("gate serve --port 8000") and lines[0].endswith("&")
    wait = [line for line in lines if line.startswith("gate wait")]
    assert len(wait) == 1
    found = re.fullmatch(r'gate wait "\$GATE_URL" --timeout (\d+) \|\| \{ cat gate\.log; exit 1; \}',
                         wait[0])
    assert found and 0 < int(found.group(1)) <= 300, wait[0]
    assert workflow()["jobs"]["gate"]["env"]["GATE_URL"] == "http://127.0.0.1:8000"


def test_the_check_writes_the_junit_the_markdown_and_the_step_summary() -> None:
    step = step_running("gate check")
    (line,) = command_lines(step)
    args = shlex.split(line)
    assert args[:3] == ["gate", "check", "claims/synthetic.yaml"]
    assert args[args.index("--markdown") + 1] == "gate-check.md"
    assert args[args.index("--junit") + 1] == "gate-report.xml"
    assert args[args.index("--json") + 1] == "gate-verdicts.json"
    assert args[args.index("--compare") + 1] == "base/gate-verdicts.json"
    # the step summary is appended by gate check itself from $GITHUB_STEP_SUMMARY
    assert "GITHUB_STEP_SUMMARY" not in (step.get("env") or {})
    assert "summary" in step["name"]


def test_the_baseline_is_the_base_branchs_last_successful_run() -> None:
    step = step_running("gh run download")
    assert step["env"]["BASE"] == "${{ github.base_ref || github.ref_name }}"
    assert step["env"]["GH_TOKEN"] == "${{ github.token }}"
    script = str(step["run"])
    assert "gh run list" in script and "--workflow gate.yml" in script
    assert '--branch "$BASE" --event push --status success --limit 1' in script
    assert "--name gate-report --dir base" in script
    assert command_lines(step)[-1] == (
        "[ -f base/gate-verdicts.json ] || echo '{\"verdicts\": []}' > base/gate-verdicts.json"
    )
    names = [s.get("name") or s.get("uses") for s in steps()]
    assert names.index(step["name"]) < names.index(step_running("gate check")["name"])
    upload = [s for s in steps() if str(s.get("uses", "")).startswith("actions/upload-artifact")]
    assert upload[0]["with"]["name"] == "gate-report"
    assert "gate-verdicts.json" in upload[0]["with"]["path"]


def _comment_step(job_steps: list[dict[str, Any]]) -> dict[str, Any]:
    (step,) = [s for s in job_steps if str(s.get("uses", "")).startswith("actions/github-script")]
    script = step["with"]["script"]
    assert f"const marker = '{MARKER}';" in script
    assert "readFileSync('gate-check.md'" in script
    assert "c.body.includes(marker)" in script
    assert "updateComment" in script and "createComment" in script
    return step


def test_the_lab_example_reads_a_persistent_server_with_a_read_token() -> None:
    data: dict[str, Any] = yaml.safe_load(LAB_WORKFLOW.read_text())
    assert MARKER in LAB_WORKFLOW.read_text()
    job = data["jobs"]["gate"]
    assert job["env"]["GATE_URL"] == "${{ secrets.GATE_URL }}"
    assert job["env"]["GATE_TOKEN"] == "${{ secrets.GATE_TOKEN }}"
    assert data["permissions"] == {"contents": "read", "pull-requests": "write", "actions": "read"}
    runs = [str(s.get("run", "")) for s in job["steps"]]
    assert not any("gate serve" in r or "gate produce" in r for r in runs)  # no throwaway service
    (check,) = [shlex.split(line) for r in runs for line in r.splitlines() if "gate check" in line]
    assert check[:3] == ["gate", "check", "$CLAIMS"] and "--stored" in check
    assert check[check.index("--compare") + 1] == "base/gate-verdicts.json"
    assert check[check.index("--json") + 1] == "gate-verdicts.json"
    assert check[check.index("--base-url") + 1] == "$GATE_URL"
    assert any("gh run download" in r and "--workflow gate-lab.yml" in r for r in runs)
    step = _comment_step(job["steps"])
    assert " ".join(str(step["if"]).split()).startswith(
        "always() && github.event_name == 'pull_request'"
    )


def test_the_pr_comment_step_posts_or_updates_the_marked_comment() -> None:
    step = _comment_step(steps())
    condition = " ".join(str(step["if"]).split())
    assert condition.startswith("always() && github.event_name == 'pull_request'")
    assert "hashFiles('gate-check.md')" in condition
    script = step["with"]["script"]
    assert f"const marker = '{MARKER}';" in script
    assert "readFileSync('gate-check.md'" in script
    assert "c.body.includes(marker)" in script
    assert "updateComment" in script and "createComment" in script
    names = [s.get("name") or s.get("uses") for s in steps()]
    assert names.index(step["name"]) > names.index(step_running("gate check")["name"])
    upload = [s for s in steps() if str(s.get("uses", "")).startswith("actions/upload-artifact")]
    assert upload and upload[0]["if"] == "always()"
    assert "gate-check.md" in upload[0]["with"]["path"]


@pytest.fixture
def no_extras(tmp_path: Path) -> dict[str, str]:
    """An environment where the extras' modules (sim and test) cannot be imported."""
    folder = tmp_path / "no_extras"
    folder.mkdir()
    blocked = sorted(SIM_MODULES | TEST_MODULES)
    (folder / "sitecustomize.py").write_text(BLOCKER.format(blocked=blocked))
    path = os.pathsep.join(filter(None, [str(folder), os.environ.get("PYTHONPATH")]))
    return {"PYTHONPATH": path}


def test_the_blocker_blocks(no_extras: dict[str, str]) -> None:
    done = subprocess.run(
        [sys.executable, "-c", "import mujoco"], capture_output=True, text=True,
        env={**os.environ, **no_extras}, timeout=60,
    )
    assert done.returncode == 1 and "extra not installed" in done.stderr


def test_the_job_runs_its_commands_without_the_extras(
    database: Database, tmp_path: Path, no_extras: dict[str, str]
) -> None:
    job = tmp_path / "job"
    shutil.copytree(REPO / "claims", job / "claims")
    summary = tmp_path / "step-summary.md"
    with start_server(database.url, tmp_path / "server.log", **no_extras) as server:
        env = {
            **os.environ,
            **no_extras,
            **{k: str(v) for k, v in workflow()["jobs"]["gate"]["env"].items()},
            "GATE_URL": server.url,
            "GITHUB_STEP_SUMMARY": str(summary),
            "PATH": os.pathsep.join([str(Path(sys.executable).parent), os.environ["PATH"]]),
        }
        serve = command_lines(step_running("gate serve"))
        # the fetch step runs whole, as GitHub runs it (bash -e); here no earlier run can
        # be found (no gh, no repository), so it falls back to the empty verdict set
        fetch = ["set -eo pipefail\n" + str(step_running("gh run download")["run"])]
        commands = [
            *[line for line in serve if not line.startswith("gate serve")],
            *command_lines(step_running("gate produce")),
            *fetch,
            *command_lines(step_running("gate check")),
        ]
        for command in commands:
            done = subprocess.run(
                ["bash", "-c", command], cwd=job, env=env, capture_output=True, text=True,
                timeout=600,
            )
            assert done.returncode == 0, f"{command}\n{done.stdout}\n{done.stderr}"
            assert "extra not installed" not in done.stderr
        assert "5 of 5 verdicts as expected" in done.stderr
        table = (job / "gate-check.md").read_text()
        assert summary.read_text() == table
        # the next run's baseline is this run's artifact (what `gh run download` fetches)
        shutil.copy(job / "gate-verdicts.json", job / "base" / "gate-verdicts.json")
        (again,) = command_lines(step_running("gate check"))
        done = subprocess.run(["bash", "-c", again], cwd=job, env=env, capture_output=True,
                              text=True, timeout=600)
        assert done.returncode == 0, done.stderr
    names = [
        c["name"] for c in yaml.safe_load((REPO / "claims" / "synthetic.yaml").read_text())["claims"]
    ]
    assert table.startswith(MARKER + "\n")
    assert "gate check passed: 5 of 5 verdicts as expected" in table
    lines = table.splitlines()
    assert "Compared with `base/gate-verdicts.json`: 0 changed, 5 new, 0 removed, 0 unchanged." in lines
    changes = lines[lines.index("#### Verdict changes") + 4:][:5]
    assert [row.split(" | ")[0][2:] for row in changes] == names
    assert all(" | new → " in row for row in changes)
    header, rows = parse_table(table[table.index("<details>"):].replace("</details>", ""))
    assert [row[1] for row in rows] == names
    second = (job / "gate-check.md").read_text().splitlines()
    assert "Compared with `base/gate-verdicts.json`: 0 changed, 0 new, 0 removed, 5 unchanged." in second
    assert "No verdict changed." in second
    assert (job / "gate-report.xml").is_file()
