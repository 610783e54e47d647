"""``tavc sweep`` on Ctrl-C and with a scheduler that is not there, as a user sees it."""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
from group_interrupt import REPO, Command, assert_one_line_exit_130
from subprocesses import checkout_env, default_sigint

from tavc_sched.model import model_path

pytest.importorskip("distributed")

SWEEP = """
[sweep]
name = "ctrl-c"
base = "{base}"
seed = 3
trials = 200
hours = 0.3
convergence_hours = 0.1

[convergence]
window_hours = 0.1

[grid]
"learner.epsilon" = [0.05, 0.2]
"""


def _tavc(*argv: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "tavc_sched", *argv], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=checkout_env(), preexec_fn=default_sigint, **kwargs)


def _trials(store: Path) -> dict[Path, bytes]:
    return {p: p.read_bytes() for p in store.rglob("trial-*.parquet")}


@pytest.mark.parametrize("moment", ["start-up", "mid-run", "shutdown"])
def test_ctrl_c_prints_one_line_exits_130_and_the_rerun_resumes(tmp_path, moment):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(SWEEP.format(base=model_path("scenarios/paper_base.toml")))
    store = tmp_path / "store"
    # SIGINT to the whole process group, Dask's worker processes included, as Ctrl-C
    # in a terminal does (group_interrupt).
    cmd = Command("sweep", str(sweep), "--local", "1", "--out", str(store), "--quiet")
    if moment == "start-up":  # the local cluster's worker is starting, no trial stored
        cmd.wait_for(cmd.workers)
        assert not _trials(store)
    else:
        cmd.wait_for(lambda: len(_trials(store)) >= 2)
    cmd.interrupt(again_after=0.1 if moment == "shutdown" else None)
    assert_one_line_exit_130(
        cmd, f"tavc sweep: interrupted; finished trials are kept in {store}, run the same "
             "command again to resume")
    if moment != "mid-run":
        return
    before = _trials(store)
    assert len(before) >= 2

    # The rerun (2 trials per point) skips what is stored and rewrites none of it.
    done_small = sum(1 for p in before if int(p.stem.split("-")[1]) < 2)
    rerun = _tavc("sweep", str(sweep), "--local", "1", "--out", str(store), "--quiet",
                  "--trials", "2")
    out, err = rerun.communicate(timeout=120)
    assert rerun.returncode == 0, err
    ran = 4 - done_small
    assert re.search(rf"\b{ran} trials? run, {done_small} already done, 4 in all", err), err
    after = _trials(store)
    assert all(after[p] == data for p, data in before.items())


def test_an_unreachable_scheduler_is_exit_2_within_10_s(tmp_path):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(SWEEP.format(base=model_path("scenarios/paper_base.toml")))
    start = time.monotonic()
    proc = _tavc("sweep", str(sweep), "--scheduler", "tcp://127.0.0.1:1",
                 "--out", str(tmp_path / "store"))
    _, err = proc.communicate(timeout=60)
    elapsed = time.monotonic() - start
    assert proc.returncode == 2
    assert elapsed < 10, f"took {elapsed:.1f} s"
    (line,) = err.strip().splitlines()
    assert line.startswith("tavc sweep: error: --scheduler: cannot reach a Dask scheduler at "
                           "tcp://127.0.0.1:1")
    assert not (tmp_path / "store").exists()  # nothing written for a sweep that never ran
