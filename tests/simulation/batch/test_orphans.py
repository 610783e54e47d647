"""Workers do not outlive a parent killed outright (SIGKILL: no clean-up runs).

Found when a ``tavc reproduce`` killed with SIGTERM left its two pool workers running,
adopted by init, for as long as anyone cared to look.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from subprocesses import checkout_env

ROOT = Path(__file__).resolve().parents[3]

PARENT = textwrap.dedent("""
    import sys, time
    from tavc_sched.simulation.batch.runner import make_executor

    def main():
        pool = make_executor(2)
        futures = [pool.submit(time.sleep, 60) for _ in range(2)]
        time.sleep(3)   # let the workers start and take their tasks
        print(" ".join(str(p) for p in pool._processes), flush=True)
        time.sleep(60)

    if __name__ == "__main__":
        main()
""")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A zombie is dead for our purpose.
    try:
        return "Z" not in Path(f"/proc/{pid}/stat").read_text().split()[2]
    except OSError:
        return True


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_workers_exit_when_the_parent_is_killed(tmp_path):
    script = tmp_path / "parent.py"
    script.write_text(PARENT)
    env = checkout_env()
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True,
                            env=env, cwd=ROOT)
    try:
        workers = [int(p) for p in proc.stdout.readline().split()]
        assert len(workers) == 2 and all(_alive(p) for p in workers)
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and any(_alive(p) for p in workers):
            time.sleep(0.2)
        assert not any(_alive(p) for p in workers), "orphaned workers still running"
    finally:
        if proc.poll() is None:
            proc.kill()
        for pid in locals().get("workers", []):
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
