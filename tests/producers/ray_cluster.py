"""A real two-node Ray cluster on loopback for the tests: a head and one worker node.

Each node is a ``ray start --block`` process of its own, with one CPU, a 100 MB object
store and no dashboard, under a private ``--temp-dir``. Stopping ends exactly the
processes this cluster started, by their PIDs (the two ``ray start`` processes and
every process below them: GCS, raylets, workers); never ``ray stop``, which ends every
Ray process of the user, another test's or engineer's included.
"""

from __future__ import annotations

import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from tests.utils.server import wait_until

RAY = str(Path(sys.executable).with_name("ray"))
NODE_OPTIONS = ("--num-cpus=1", "--object-store-memory=100000000", "--block")
HEAD_OPTIONS = ("--include-dashboard=false", "--disable-usage-stats")


def _free_port() -> int:
    # `ray start --port` needs a number; the kernel's pick, released just before use
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def _children() -> dict[int, list[int]]:
    tree: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        parent = int(stat.rsplit(")", 1)[1].split()[1])
        tree.setdefault(parent, []).append(int(entry.name))
    return tree


def descendants(pids: list[int]) -> list[int]:
    """``pids`` and every process below them, parents first."""
    tree, out, todo = _children(), [], list(pids)
    while todo:
        pid = todo.pop(0)
        out.append(pid)
        todo.extend(tree.get(pid, []))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _mentioning(text: str) -> list[int]:
    """Processes whose command line names ``text`` (this cluster's temp dir)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if text in (entry / "cmdline").read_bytes().decode(errors="replace"):
                    found.append(int(entry.name))
            except OSError:
                continue
    return found


@dataclass
class RayCluster:
    temp_dir: Path
    port: int
    env: dict[str, str]
    log: Path
    processes: list[subprocess.Popen[bytes]] = field(default_factory=list)

    @property
    def address(self) -> str:
        return f"127.0.0.1:{self.port}"

    def _start(self, *args: str) -> None:
        with self.log.open("ab") as log:
            self.processes.append(
                subprocess.Popen(
                    [RAY, "start", *args, *NODE_OPTIONS, f"--temp-dir={self.temp_dir}"],
                    env=self.env,
                    stdout=log,
                    stderr=subprocess.STDOUT,
                    start_new_session=True,  # a Ctrl-C of the test run reaches it via stop()
                )
            )

    def alive_nodes(self) -> int:
        probe = subprocess.run(
            [RAY, "status", f"--address={self.address}"],
            capture_output=True,
            text=True,
            env=self.env,
            timeout=60,
        )
        if probe.returncode != 0:
            return 0
        active = probe.stdout.split("Active:", 1)[-1].split("Pending:", 1)[0]
        return active.count("node_")

    def start(self, timeout: float = 120) -> None:
        self._start("--head", "--node-ip-address=127.0.0.1", f"--port={self.port}", *HEAD_OPTIONS)
        wait_until(
            lambda: self.alive_nodes() >= 1 or self._dead(),
            timeout,
            interval=1,
            message=f"the Ray head on {self.address}",
        )
        if self._dead():
            raise AssertionError(f"ray start --head ended:\n{self.log.read_text()}")
        self._start(f"--address={self.address}", "--node-ip-address=127.0.0.1")
        wait_until(
            lambda: self.alive_nodes() >= 2 or self._dead(),
            timeout,
            interval=1,
            message="the Ray worker node to join",
        )
        if self._dead():
            raise AssertionError(f"a ray start process ended:\n{self.log.read_text()}")

    def _dead(self) -> bool:
        return any(p.poll() is not None for p in self.processes)

    def stop(self) -> None:
        # SIGTERM first (a node drains for up to 30 s, so the wait is cut at 5), then KILL
        pids = descendants([p.pid for p in self.processes])
        for sig in (signal.SIGTERM, signal.SIGKILL):
            for pid in reversed(pids):  # children first: a raylet does not restart them
                if _alive(pid):
                    try:
                        os.kill(pid, sig)
                    except ProcessLookupError:
                        pass
            deadline = time.monotonic() + 5
            while any(_alive(pid) for pid in pids) and time.monotonic() < deadline:
                time.sleep(0.1)
        for process in self.processes:
            process.wait(timeout=10)
        # a process started by this cluster but re-parented away would still name its dir
        for pid in _mentioning(str(self.temp_dir)):
            if pid != os.getpid():
                os.kill(pid, signal.SIGKILL)
        shutil.rmtree(self.temp_dir, ignore_errors=True)


def start_cluster(log: Path, **env: str) -> RayCluster:
    """A started cluster; ``env`` is its nodes' environment (their workers inherit it).

    Ray's token authentication is on (Ray's default): the token is a private file that
    the nodes and every client of this cluster read through ``RAY_AUTH_TOKEN_PATH``
    (in ``cluster.env``), never ``~/.ray``.
    """
    # short: Ray's socket paths under the temp dir must fit in 107 bytes
    temp_dir = Path(tempfile.mkdtemp(prefix="rt", dir="/tmp"))
    token = temp_dir / "auth_token"
    token.write_text(secrets.token_hex(32))
    token.chmod(0o600)
    node_env = {**os.environ, **env, "RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN_PATH": str(token)}
    cluster = RayCluster(temp_dir, _free_port(), node_env, log)
    try:
        cluster.start()
    except BaseException:
        cluster.stop()
        raise
    return cluster
