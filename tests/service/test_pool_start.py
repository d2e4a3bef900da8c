"""The evaluation pool starts its workers from one fork server and is quiet whenever it
stops: at interpreter exit in the middle of a start, or closed while starting."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from gate_service.verdicts import pool as pool_module
from gate_service.verdicts.pool import EvaluationPool, evaluation

pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="reads /proc (Linux)")

REPO = Path(__file__).resolve().parents[2]

EXIT_DURING_START = textwrap.dedent(
    """
    import sys, time
    from gate_service.verdicts.pool import pool_for

    if __name__ == "__main__":
        pool_for(2, 0, 60.0).start()
        time.sleep(float(sys.argv[1]))
        raise SystemExit(2)
    """
)


def _stat(pid: int) -> list[str]:
    """Fields of /proc/PID/stat after the command name: [0] state, [1] ppid, [16] nice."""
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except OSError:
        return False
    return _stat(pid)[0] != "Z"


@pytest.mark.parametrize("delay_s", [0.0, 0.3, 1.5])
def test_exit_in_the_middle_of_a_start_is_quiet(tmp_path: Path, delay_s: float) -> None:
    # the start thread used to die at exit with "OSError: handle is closed" (atexit closed
    # the pipe it was polling): gate demo on a missing folder printed it under its error
    script = tmp_path / "exit_during_start.py"
    script.write_text(EXIT_DURING_START)
    path = os.pathsep.join(p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p)
    env = {**os.environ, "PYTHONPATH": path}
    started = time.monotonic()
    done = subprocess.run(
        [sys.executable, str(script), str(delay_s)],
        env=env, cwd=tmp_path, capture_output=True, text=True, timeout=120,
    )
    assert done.returncode == 2
    assert done.stderr == "" and done.stdout == ""
    assert time.monotonic() - started < delay_s + 30  # the exit does not wait for the imports


FORKED_BUT_NOT_SENT = textwrap.dedent(
    """
    import os
    from multiprocessing import forkserver
    from gate_service.verdicts import pool

    if __name__ == "__main__":
        pool.start_context()
        forkserver.ensure_running()
        # the fork server forks a worker, whose start data this process never writes:
        # where an exit stops the start thread between the fork and the write
        status_r, data_w = forkserver.connect_to_new_process([])
        child = forkserver.read_signed(status_r)
        pool._stop_fork_server()
        print(child, flush=True)
        raise SystemExit(2)
    """
)


def test_a_worker_forked_but_not_yet_sent_its_start_is_stopped_at_exit(tmp_path: Path) -> None:
    # seen once in a CI run: the exit came between the fork server's fork and the write of
    # the worker's start data, and the worker printed "EOFError: Ran out of input"
    script = tmp_path / "forked_but_not_sent.py"
    script.write_text(FORKED_BUT_NOT_SENT)
    path = os.pathsep.join(p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p)
    done = subprocess.run(
        [sys.executable, str(script)], env={**os.environ, "PYTHONPATH": path},
        cwd=tmp_path, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert done.stderr == ""
    assert not _alive(int(done.stdout))


def test_workers_fork_from_one_server_and_a_close_while_starting_is_quiet() -> None:
    pool = EvaluationPool(workers=2, queue=0, time_limit_s=60)
    try:
        assert pool.wait_started(120)
        workers = list(pool._live)
        assert len(workers) == 2 and all(w.ready for w in workers)
        # both are children of the one fork server, not of this (threaded) process
        parents = {int(_stat(w.process.pid)[1]) for w in workers}
        assert len(parents) == 1 and os.getpid() not in parents
        # at the workers' priority: below this process's by WORKER_NICENESS, not twice that
        wanted = min(19, os.nice(0) + pool_module.WORKER_NICENESS)
        assert [int(_stat(w.process.pid)[16]) for w in workers] == [wanted, wanted]
    finally:
        pool.close()
    assert not any(_alive(w.process.pid) for w in workers)

    closing = EvaluationPool(workers=2, queue=0, time_limit_s=60)
    closing.start()
    closing.close(wait_s=120)  # stops the start in progress, then what it started
    assert not closing.starting and not closing._live
    closing.start()  # after close: nothing starts
    assert not closing.starting


def test_a_worker_from_the_fork_server_evaluates_and_is_replaced_after_a_kill() -> None:
    pool = EvaluationPool(workers=1, queue=0, time_limit_s=60)
    try:
        assert pool.wait_started(120)
        (worker,) = pool._live
        worker.process.kill()
        worker.process.join(10)
        with pytest.raises(pool_module.WorkerFailed):
            pool.run(evaluation, None, None)
        # the place is free again: the next job gets a new worker, forked from the server
        with pytest.raises(RuntimeError, match="claim evaluation failed"):
            pool.run(evaluation, None, None)
        assert len(pool._live) == 1 and next(iter(pool._live)) is not worker
    finally:
        pool.close()
