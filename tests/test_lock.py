"""The lock (requirements/, docs/lock.md): it admits every requirement pyproject.toml states,
pins each package once with its hashes, the image locks agree with the full one, and every
installer of the project installs from it."""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest
from packaging.markers import Marker
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parent.parent
LOCKS = ROOT / "requirements"
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
_PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;\\]+)\s*(?:;\s*([^\\]+?))?\s*\\?$")
_HASH = re.compile(r"^\s+--hash=sha256:([0-9a-f]{64})\s*\\?$")


@dataclass(frozen=True)
class Pin:
    version: str
    marker: str | None
    hashes: frozenset[str]


def parse_lock(text: str) -> dict[str, Pin]:
    """``name -> Pin`` of a ``uv pip compile --generate-hashes`` file; raises on a package
    pinned twice, a line that is neither pin, hash nor comment, or a pin without hashes."""
    pins: dict[str, Pin] = {}
    current: tuple[str, str, str | None] | None = None
    hashes: set[str] = set()

    def close() -> None:
        if current is not None:
            name, version, marker = current
            assert hashes, f"{name}=={version} has no hash"
            assert name not in pins, f"{name} is pinned twice"
            pins[name] = Pin(version, marker, frozenset(hashes))

    for line in text.splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if match := _HASH.match(line):
            assert current is not None, f"a hash before any pin: {line!r}"
            hashes.add(match.group(1))
            continue
        match = _PIN.match(line)
        assert match, f"not a pin, a hash or a comment: {line!r}"
        close()
        current = (str(canonicalize_name(match.group(1))), match.group(2), match.group(3))
        hashes = set()
    close()
    return pins


def lock(name: str) -> dict[str, Pin]:
    return parse_lock((LOCKS / name).read_text(encoding="utf-8"))


def _requirements(*extras: str) -> list[Requirement]:
    project = PYPROJECT["project"]
    lines = list(PYPROJECT["build-system"]["requires"]) + list(project["dependencies"])
    for extra in extras:
        lines += project["optional-dependencies"][extra]
    return [Requirement(line) for line in lines]


def _unadmitted(pins: dict[str, Pin], requirements: list[Requirement]) -> list[str]:
    """The requirements (that apply on Linux, Python 3.11) the pins do not satisfy."""
    environment = {"sys_platform": "linux", "python_version": "3.11", "extra": ""}
    out = []
    for req in requirements:
        if req.marker is not None and not req.marker.evaluate(environment):
            continue
        pin = pins.get(str(canonicalize_name(req.name)))
        if pin is None or not req.specifier.contains(pin.version, prereleases=True):
            out.append(f"{req} (locked: {pin.version if pin else 'absent'})")
    return out


def test_parse_lock_reads_pins_markers_and_hashes() -> None:
    text = (
        "# header\n"
        "Foo_Bar==1.2 \\\n"
        "    --hash=sha256:" + "a" * 64 + " \\\n"
        "    --hash=sha256:" + "b" * 64 + "\n"
        "    # via x\n"
        "uvloop==0.24.0 ; sys_platform != 'win32' \\\n"
        "    --hash=sha256:" + "c" * 64 + "\n"
    )
    pins = parse_lock(text)
    assert pins == {
        "foo-bar": Pin("1.2", None, frozenset({"a" * 64, "b" * 64})),
        "uvloop": Pin("0.24.0", "sys_platform != 'win32'", frozenset({"c" * 64})),
    }
    with pytest.raises(AssertionError, match="has no hash"):
        parse_lock("foo==1\n")
    with pytest.raises(AssertionError, match="pinned twice"):
        parse_lock(text + "foo-bar==1.3 \\\n    --hash=sha256:" + "d" * 64 + "\n")
    with pytest.raises(AssertionError, match="not a pin"):
        parse_lock("foo>=1\n")


def test_the_full_lock_admits_every_stated_requirement() -> None:
    extras = tuple(PYPROJECT["project"]["optional-dependencies"])
    assert {"sim", "test", "ray"} <= set(extras)
    assert _unadmitted(lock("lock.txt"), _requirements(*extras)) == []


def test_each_image_lock_admits_its_requirements() -> None:
    assert _unadmitted(lock("lock-service.txt"), _requirements()) == []
    assert _unadmitted(lock("lock-sim.txt"), _requirements("sim")) == []
    # the service image carries no test, ray or sim package
    service = lock("lock-service.txt")
    assert not {"pytest", "ray", "mujoco", "jax", "playwright"} & set(service)


@pytest.mark.parametrize("name", ["lock-service.txt", "lock-sim.txt"])
def test_image_locks_agree_with_the_full_lock(name: str) -> None:
    full, part = lock("lock.txt"), lock(name)
    differ = {
        pkg: (pin.version, full[pkg].version if pkg in full else None)
        for pkg, pin in part.items()
        if pkg not in full or (pin.version, pin.hashes) != (full[pkg].version, full[pkg].hashes)
    }
    assert differ == {}
    assert set(lock("lock-service.txt")) <= set(lock("lock-sim.txt"))


def test_the_build_backend_is_locked_as_pyproject_states_it() -> None:
    stated = [
        line.strip()
        for line in (LOCKS / "build.in").read_text(encoding="utf-8").splitlines()
        if line.strip() and not line.startswith("#")
    ]
    assert stated == PYPROJECT["build-system"]["requires"]


def test_markers_in_the_lock_are_valid() -> None:
    for pin in lock("lock.txt").values():
        if pin.marker is not None:
            Marker(pin.marker)  # raises on a malformed marker


def _text(path: str) -> str:
    return (ROOT / path).read_text(encoding="utf-8")


def test_every_installer_installs_from_the_lock() -> None:
    ci = _text(".ci/run")
    assert "pip install -q --require-hashes -r requirements/lock.txt" in ci
    assert "pip install -q --no-deps --no-build-isolation -e ." in ci
    assert "-e '.[" not in ci  # no unlocked install of the extras
    dockerfile = _text("docker/Dockerfile")
    assert "--require-hashes -r /src/requirements/lock-service.txt" in dockerfile
    assert "--require-hashes -r /src/requirements/lock-sim.txt" in dockerfile
    assert "tomllib" not in dockerfile  # no requirement list read from pyproject.toml
    test_sh = _text("docker/test.sh")
    assert 'requirements="$root/requirements/lock-service.txt"' in test_sh
    assert 'requirements="$root/requirements/lock-sim.txt"' in test_sh
    assert "--require-hashes --wheel-dir" in test_sh
    readme = _text("data/README.md")
    assert "pip install --require-hashes -r requirements/lock.txt" in readme


def test_the_lock_was_written_by_its_compile_script() -> None:
    for name in ("lock.txt", "lock-service.txt", "lock-sim.txt"):
        header = _text(f"requirements/{name}").splitlines()[:2]
        assert header[1].strip() == "#    bash requirements/compile.sh", name
    script = _text("requirements/compile.sh")
    for name in ("lock.txt", "lock-service.txt", "lock-sim.txt"):
        assert f"requirements/{name}" in script
