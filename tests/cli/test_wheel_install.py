"""``gate demo`` from a wheel: the package data it needs ship in the wheel, not the checkout.

The wheel is built from a copy of the sources (so no build/ appears in the checkout),
installed with ``pip install --target`` into a temporary folder, and run from a folder
outside the repository with ``python -I`` (no PYTHONPATH, no cwd on sys.path) and that
folder first on sys.path. The editable install's finder sits at the end of
``sys.meta_path``, after the path finder, so the installed copy wins; the test checks
that it did rather than trusting it.
"""

from __future__ import annotations

import importlib.metadata
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tests.utils.paths import REPO

SOURCES = (
    "pyproject.toml", "README.md", "schemas", "gate_client", "gate_service", "producers", "migrations"
)
#: Research code and the checks beside the service: copied into the build's source tree
#: too, so it is the package list of pyproject.toml, not the copy, that keeps them out.
BESIDE = ("calibration", "benchmarks", "tests", "scripts")
#: The top-level folders of the wheel: the service, its producers and migrations only.
SHIPPED = {"schemas", "gate_client", "gate_service", "producers", "migrations"}


def _offline_backend() -> bool:
    """True when this environment's setuptools meets pyproject's build requirement."""
    try:
        version = importlib.metadata.version("setuptools")
    except importlib.metadata.PackageNotFoundError:
        return False
    return int(version.split(".")[0]) >= 77


def build_wheel(tmp: Path) -> Path:
    source = tmp / "src"
    source.mkdir()
    for name in SOURCES + BESIDE:
        if (REPO / name).is_dir():
            shutil.copytree(REPO / name, source / name,
                            ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copy2(REPO / name, source / name)
    dist = tmp / "dist"
    isolation = ["--no-build-isolation"] if _offline_backend() else []
    done = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", *isolation, "-q", "-w", str(dist),
         str(source)],
        capture_output=True, text=True, timeout=600,
    )
    if done.returncode != 0 and not isolation and "setuptools" in done.stderr and (
        "No matching distribution" in done.stderr or "Could not find a version" in done.stderr
    ):
        pytest.skip("no setuptools>=77 here and no package index to fetch it from")
    assert done.returncode == 0, done.stdout + done.stderr
    (wheel,) = dist.glob("cross_embodiment_gate-*.whl")
    return wheel


@pytest.fixture(scope="module")
def wheel_names(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    """The file list of one wheel built for this module's tests (a build is ~10 s)."""
    import zipfile

    with zipfile.ZipFile(build_wheel(tmp_path_factory.mktemp("wheel"))) as wheel:
        return wheel.namelist()


def test_wheel_holds_the_service_only(wheel_names: list[str]) -> None:
    """No simulation study (calibration/), benchmark, test or script ships: the wheel's
    top-level folders are the service's packages and its dist-info."""
    assert all((REPO / name / "__init__.py").is_file() for name in BESIDE[:3])
    tops = {name.split("/")[0] for name in wheel_names}
    (info,) = [top for top in tops if top.endswith(".dist-info")]
    assert tops - {info} == SHIPPED
    research = [n for n in wheel_names if n.startswith(tuple(f"{b}/" for b in BESIDE))]
    assert research == []
    assert "gate_service/verdicts/service.py" in wheel_names
    assert not any("calibration" in name for name in wheel_names)


def test_wheel_holds_every_embodiment_module_and_plan(wheel_names: list[str]) -> None:
    """The producer's sub-packages (sim, tasks, policies, experiments) and its plan files
    ship: the wheel holds exactly the checkout's modules and ``plans/*.json``."""

    package = REPO / "producers" / "embodiment"
    wanted = {
        str(path.relative_to(REPO))
        for pattern in ("**/*.py", "plans/*.json")
        for path in package.glob(pattern)
        if "__pycache__" not in path.parts
    }
    assert any(name.startswith("producers/embodiment/sim/") for name in wanted)
    shipped = {
        name
        for name in wheel_names
        if name.startswith("producers/embodiment/") and name.endswith((".py", ".json"))
    }
    assert shipped == wanted


@pytest.mark.slow
@pytest.mark.usefixtures("menagerie_root")  # the demo child loads robot models
def test_demo_runs_from_a_wheel_install_outside_the_checkout(tmp_path: Path) -> None:
    wheel = build_wheel(tmp_path)
    target = tmp_path / "site"
    done = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target),
         str(wheel)],
        capture_output=True, text=True, timeout=600,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert (target / "gate_service" / "cli" / "claims" / "paper.yaml").is_file()

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    code = (
        "import sys; sys.path.insert(0, sys.argv[1])\n"
        "import gate_service\n"
        "print('gate_service from', gate_service.__file__, flush=True)\n"
        "from gate_service.cli import main\n"
        "sys.exit(main(['demo', '--data', sys.argv[2]]))"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("GATE_DATABASE_URL", "GATE_URL")}
    done = subprocess.run(
        [sys.executable, "-I", "-c", code, str(target), str(REPO / "data")],
        capture_output=True, text=True, cwd=elsewhere, env=env, timeout=900,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.splitlines()
    origin = Path(lines[0].removeprefix("gate_service from ")).resolve()
    assert origin.is_relative_to(target.resolve()), origin  # not the checkout's copy
    packaged = target / "gate_service" / "cli" / "claims" / "paper.yaml"
    assert f"claims from {packaged.resolve()}:" in done.stdout
    claims = yaml.safe_load(packaged.read_text())["claims"]
    verdict_lines = [line for line in lines if line.startswith(("ok   ", "FAIL "))]
    assert [line.split()[1] for line in verdict_lines] == [claim["name"] for claim in claims]
    assert not (elsewhere / "gate.db").exists()  # the demo's database is temporary
