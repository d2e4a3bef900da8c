"""Choosing an executor: Ray's task options, and a clear line where Ray is missing."""

from __future__ import annotations

import subprocess
import sys

import pytest

from producers.executors import make_executor
from producers.ray_executor import task_options
from tests.utils.paths import REPO
from tests.utils.server import LiveServer


def test_resources_become_ray_task_options() -> None:
    assert task_options({}) == {"num_cpus": 1.0}
    assert task_options({"num_cpus": 2, "num_gpus": 0.5}) == {"num_cpus": 2, "num_gpus": 0.5}
    assert task_options({"memory": 1e9, "mjx_gpu": 1}) == {
        "num_cpus": 1.0,
        "memory": 1e9,
        "resources": {"mjx_gpu": 1},
    }


def test_unknown_executor() -> None:
    with pytest.raises(ValueError, match="unknown executor 'dask' \\(known: local, ray\\)"):
        make_executor("dask", 1)


def test_missing_ray_extra_is_one_line_and_exit_2(live_server: LiveServer) -> None:
    # the ray module made unimportable, as in an install without the extra
    code = (
        "import sys; sys.modules['ray'] = None; from gate_service.cli import main; "
        f"sys.exit(main(['produce', 'synthetic', '--plan', 'smoke', '--url', "
        f"'{live_server.url}', '--executor', 'ray']))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=120
    )
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1, done.stderr
    assert "the ray executor needs the ray extra: install it with pip install" in done.stderr
