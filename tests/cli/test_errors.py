"""Every user-facing failure is one stderr line ``gate: error: ...`` and exit 2, never a traceback."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import pytest

from gate_service.cli import main, schemas_cmd
from gate_service.cli.connection import connect
from gate_service.cli.errors import CommandError
from gate_service.errors import Conflict
from producers.client import ServiceRefused
from tests.utils.paths import REPO


def run(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, *args], env=env or dict(os.environ), cwd=REPO,
        capture_output=True, text=True, timeout=120,
    )


def assert_one_error_line(done: subprocess.CompletedProcess[str], *fragments: str) -> str:
    assert done.returncode == 2, done.stdout + done.stderr
    assert "Traceback" not in done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("gate: error: "), done.stderr
    for fragment in fragments:
        assert fragment in lines[0]
    return lines[0]


def test_schemas_export_into_an_impossible_folder() -> None:
    done = run("-m", "gate_service.cli", "schemas", "export", "/proc/nope")
    assert_one_error_line(done, "/proc/nope")


def test_db_upgrade_with_an_unreachable_database_hides_the_password() -> None:
    env = {**os.environ, "GATE_DATABASE_URL": "postgresql+psycopg://gate:secret@127.0.0.1:9/gate"}
    line = assert_one_error_line(run("-m", "gate_service.cli", "db", "upgrade", env=env),
                                 "database postgresql+psycopg://gate:***@127.0.0.1:9/gate")
    assert "secret" not in line


def test_a_bad_setting_names_its_variable() -> None:
    env = {**os.environ, "GATE_MAX_BODY_BYTES": "lots"}
    assert_one_error_line(run("-m", "gate_service.cli", "db", "upgrade", env=env),
                          "GATE_MAX_BODY_BYTES")


def test_produce_embodiment_without_the_sim_extra() -> None:
    code = (
        "import sys; sys.modules['mujoco'] = None\n"
        "from gate_service.cli import main\n"
        "sys.exit(main(['produce', 'embodiment', '--plan', 'smoke', '--workers', '0',"
        " '--url', 'http://127.0.0.1:9']))"
    )
    done = run("-c", code)
    assert_one_error_line(done, "sim extra", "missing module 'mujoco'", "pip install -e '.[sim]'")


def test_a_missing_module_outside_the_sim_extra_is_a_bug(monkeypatch: pytest.MonkeyPatch) -> None:
    def missing(name: str) -> None:
        raise ModuleNotFoundError(f"No module named {name!r}", name=name)

    monkeypatch.setattr(schemas_cmd, "export", lambda _args: missing("flask"))
    with pytest.raises(ModuleNotFoundError):
        main(["schemas", "export", "x"])
    monkeypatch.setattr(schemas_cmd, "export", lambda _args: missing("jax.numpy"))
    assert main(["schemas", "export", "x"]) == 2


@pytest.mark.parametrize(
    ("error", "expected", "status"),
    [
        (CommandError("two\nlines", status=3), "two lines", 3),
        (Conflict("experiment x exists with another spec"), "experiment x exists with another spec", 2),
        (ServiceRefused(422, "bad field", "claim c"), "claim c: the service refused it (422): bad field", 2),
        (PermissionError(13, "Permission denied", "/etc/x"), "/etc/x: Permission denied", 2),
        (ConnectionResetError("reset by peer"), "reset by peer", 2),
    ],
)
def test_each_error_type_becomes_one_line(
    error: Exception, expected: str, status: int,
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
) -> None:
    def fail(_args: argparse.Namespace) -> int:
        raise error

    monkeypatch.setattr(schemas_cmd, "export", fail)
    assert main(["schemas", "export", "x"]) == status
    assert capsys.readouterr().err == f"gate: error: {expected}\n"


def test_anything_else_is_a_bug_and_keeps_its_traceback(monkeypatch: pytest.MonkeyPatch) -> None:
    def fail(_args: argparse.Namespace) -> int:
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(schemas_cmd, "export", fail)
    with pytest.raises(ZeroDivisionError):
        main(["schemas", "export", "x"])


def test_url_and_token_come_from_the_settings(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("GATE_URL", "http://127.0.0.1:9/")
    monkeypatch.setenv("GATE_TOKEN", "gate_from_env")
    with connect(argparse.Namespace(url=None, token=None)) as client:
        assert client.url == "http://127.0.0.1:9"
        assert client._http.headers["authorization"] == "Bearer gate_from_env"
    with connect(argparse.Namespace(url="http://127.0.0.1:10", token="flag")) as client:
        assert client.url == "http://127.0.0.1:10"
        assert client._http.headers["authorization"] == "Bearer flag"
    monkeypatch.delenv("GATE_URL")
    with pytest.raises(CommandError, match="pass --url or set GATE_URL"):
        connect(argparse.Namespace(url=None, token=None))


def test_a_missing_data_folder_for_the_demo(tmp_path: Path) -> None:
    done = run("-m", "gate_service.cli", "demo", "--data", str(tmp_path / "none"))
    assert_one_error_line(done, str(tmp_path / "none" / "entities.morphology.json"))


def test_demo_reads_the_claim_file_it_is_given(tmp_path: Path) -> None:
    done = run("-m", "gate_service.cli", "demo", "--claims", str(tmp_path / "mine.yaml"))
    assert_one_error_line(done, str(tmp_path / "mine.yaml"), "cannot read the claim file")
