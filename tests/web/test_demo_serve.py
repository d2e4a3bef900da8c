"""``gate demo --data data/ --serve``: prints the dashboard's URL and serves it until Ctrl-C,
on --port, or on a free port when that one is busy."""

from __future__ import annotations

import re
import signal
import socket
import subprocess
import sys
import threading
from pathlib import Path

import httpx

from tests.utils.paths import REPO
from tests.utils.server import gate_env, wait_until

CLAIMS = """\
claims:
  - name: pairwise-law-distance
    hypothesis: morphologically closer pairs transfer better
    kind: association
    experiment: embodiment.pairwise.v1
    outcome: transfer_gain
    x: {covariate: distance}
    metric: spearman
    direction: negative
    n_boot: 500
    expect: fail
"""
DASHBOARD = re.compile(r"gate demo: dashboard at (http://127\.0\.0\.1:(\d+))/ \(serving until Ctrl-C\)")


def test_demo_serve_prints_the_dashboard_and_stops_on_ctrl_c(tmp_path: Path) -> None:
    claims = tmp_path / "claims.yaml"
    claims.write_text(CLAIMS)
    with socket.socket() as busy:  # the asked-for port is taken: the demo must fall back
        busy.bind(("127.0.0.1", 0))
        busy.listen(1)
        port = busy.getsockname()[1]
        process = subprocess.Popen(
            [sys.executable, "-m", "gate_service.cli", "demo", "--data", str(REPO / "data"),
             "--claims", str(claims), "--serve", "--port", str(port)],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=REPO,
            env=gate_env("sqlite:///unused.db"),
        )
        lines: list[str] = []
        assert process.stdout is not None
        stream = process.stdout
        reader = threading.Thread(target=lambda: lines.extend(iter(stream.readline, "")))
        reader.start()
        try:
            found = wait_until(
                lambda: next((m for line in lines if (m := DASHBOARD.search(line))), None)
                or process.poll() is not None,
                240,
                message="gate demo to print the dashboard's URL",
            )
            assert isinstance(found, re.Match), "".join(lines)
            assert f"port {port} is busy" in "".join(lines)
            url = found.group(1)
            assert int(found.group(2)) != port
            page = httpx.get(url + "/", headers={"accept": "text/html"}, timeout=60)
            assert page.status_code == 200 and 'data-claim="pairwise-law-distance"' in page.text
            process.send_signal(signal.SIGINT)
            assert process.wait(timeout=60) == 0, "".join(lines)
        finally:
            if process.poll() is None:
                process.kill()
                process.wait(timeout=30)
            reader.join(timeout=10)
    output = "".join(lines)
    assert "gate demo: dashboard at http://127.0.0.1:" in output  # also while it runs
    assert output.rstrip().endswith("gate demo: stopped")
    assert "Traceback" not in output
