"""``tavc experiment`` and ``tavc reproduce`` on Ctrl-C: one line, exit 130, and a rerun resumes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest


def _finished(store: Path) -> set[str]:
    return {p.parent.name + "/" + p.name for p in store.rglob("trial_[0-9][0-9][0-9][0-9]")}


@pytest.mark.slow
@pytest.mark.parametrize("command", [
    ["experiment", "base", "--trials", "40", "--hours", "2"],
    ["reproduce", "--only", "table1", "--quick"],
])
def test_ctrl_c_keeps_finished_trials_and_the_rerun_resumes(tmp_path, command):
    out = tmp_path / "out"
    argv = [sys.executable, "-m", "tavc_sched.cli", *command, "--out", str(out), "--jobs", "1"]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(_finished(out)) < 2 and proc.poll() is None:
        time.sleep(0.05)
    assert proc.poll() is None, "it ended before it could be interrupted"
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    last = err.strip().splitlines()[-1]
    assert "interrupted" in last and "Traceback" not in err
    assert _finished(out)  # finished trials stay on disk, each written atomically
    before = {p: p.stat().st_mtime_ns for p in out.rglob("trial_*/*") if p.is_file()}
    again = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    after = {p: p.stat().st_mtime_ns for p in before}
    assert after == before  # the rerun loaded the finished trials instead of redoing them
