"""``tavc experiment`` and ``tavc reproduce`` on Ctrl-C: one line, exit 130, and a rerun resumes.

Ctrl-C is what a terminal sends: SIGINT to the whole process group, the worker processes
included (``group_interrupt``), at start-up (workers starting), mid-run and during the
shutdown (a second Ctrl-C right after the first).
"""

from __future__ import annotations

import json
import random
import time
from pathlib import Path

import pytest
from group_interrupt import Command, assert_one_line_exit_130

#: Trials long enough (10 h, about 0.1 s each) that two workers are still busy when
#: the test interrupts, short enough that a rerun finishes in seconds.
RUN = ("experiment", "base", "--hours", "10", "--jobs", "2", "--quiet")


def _trial_dirs(out: Path, within: str = "") -> list[Path]:
    # OUT/[within]runs/<run>/trial_NNNN. A fixed depth, not rglob: a rerun removes the
    # temporary directories an interrupted save left, and rglob would walk into them.
    return list(out.glob(f"{within}runs/*/trial_[0-9][0-9][0-9][0-9]"))


def _trials(out: Path, within: str = "") -> dict[Path, bytes]:
    return {p: p.read_bytes() for d in _trial_dirs(out, within) for p in d.iterdir()
            if p.is_file()}


def _finished(out: Path, within: str = "") -> int:
    return len(_trial_dirs(out, within))


def _kept(out: Path) -> str:
    return (f"tavc experiment: interrupted; finished trials are kept in {out}, run the same "
            "command again to resume")


@pytest.mark.parametrize("moment", ["start-up", "mid-run", "shutdown"])
def test_ctrl_c_to_the_process_group_is_one_line_and_exit_130(tmp_path, moment):
    out = tmp_path / "out"
    cmd = Command(*RUN, "--trials", "30", "--out", str(out))
    if moment == "start-up":  # workers are starting (importing), no trial has finished
        cmd.wait_for(cmd.workers)
        assert _finished(out) == 0
    else:
        cmd.wait_for(lambda: _finished(out) >= 2)
    cmd.interrupt(again_after=0.1 if moment == "shutdown" else None)
    assert_one_line_exit_130(cmd, _kept(out))
    if moment == "mid-run":
        # The same command resumes: finished trials are loaded, none is run again.
        before = _trials(out)
        rerun = Command(*RUN, "--trials", "30", "--out", str(out))
        assert rerun.finish(timeout=300) == 0, rerun.stderr
        assert all(p.read_bytes() == data for p, data in before.items())
        assert _finished(out) == 3 * 30  # base, base-random, base-frozen


def test_without_out_ctrl_c_says_nothing_was_kept_and_how_to_keep_it(tmp_path):
    cmd = Command(*RUN[:-1], "--trials", "30")  # progress lines show how far it got
    cmd.wait_for(lambda: any(line.startswith("base ") and not line.startswith("base 0/")
                             for line in cmd.lines))
    cmd.interrupt()
    assert_one_line_exit_130(
        cmd, "tavc experiment: interrupted; nothing was kept (trials are stored only with "
             "--out DIR, and rerunning with the same --out resumes)")


def test_without_out_a_finished_experiment_says_nothing_was_stored(tmp_path):
    cmd = Command("experiment", "base", "--trials", "2", "--hours", "0.2", "--jobs", "1",
                  "--quiet")
    assert cmd.finish(timeout=300) == 0, cmd.stderr
    assert cmd.messages() == [
        "tavc experiment: results not stored: add --out DIR to keep them and to resume"]


@pytest.mark.slow
def test_repeated_ctrl_c_at_random_moments_never_hangs_or_prints_a_traceback(tmp_path):
    out = tmp_path / "out"
    rng = random.Random(20040501)
    for i in range(6):
        cmd = Command(*RUN, "--trials", "200", "--out", str(out))
        # Moments from the workers' start-up to well into the run (counted in finished
        # trials, not seconds: a loaded machine starts workers slowly), then a little more.
        if i % 3 == 0:
            cmd.wait_for(cmd.workers)
        else:
            done = _finished(out) + rng.randint(1, 20)
            cmd.wait_for(lambda done=done: _finished(out) >= done)
        time.sleep(rng.uniform(0.0, 0.5))
        cmd.interrupt(again_after=rng.choice([None, 0.0, 0.05, 0.3]))
        assert_one_line_exit_130(cmd, _kept(out))
    before = _trials(out)
    assert before
    rerun = Command(*RUN, "--trials", "200", "--out", str(out))
    assert rerun.finish(timeout=600) == 0, rerun.stderr
    assert all(p.read_bytes() == data for p, data in before.items())


@pytest.mark.slow
def test_reproduce_ctrl_c_keeps_finished_trials_and_the_rerun_resumes(tmp_path):
    out = tmp_path / "out"
    # table4 runs in a worker beside table1 (paper_checks.report.INDEPENDENT), for about
    # ten seconds: the Ctrl-C reaches it mid-check, and it must end with the rest.
    argv = ("reproduce", "--only", "table1", "table4", "--quick", "--out", str(out),
            "--jobs", "2", "--quiet")
    within = "trials/*/*/"  # OUT/trials/<backend>/<settings>/runs/<run>/trial_NNNN
    cmd = Command(*argv)
    cmd.wait_for(lambda: _finished(out, within) >= 2 and cmd.workers())
    cmd.interrupt(again_after=0.1)
    assert_one_line_exit_130(
        cmd, f"tavc reproduce: interrupted; finished checks and trials are kept in {out}, run "
             "the same command again to resume")
    before = _trials(out, within)
    rerun = Command(*argv)
    assert rerun.finish(timeout=600) == 0, rerun.stderr
    assert all(p.read_bytes() == data for p, data in before.items())


@pytest.mark.slow
def test_reproduce_ctrl_c_keeps_every_check_it_reported_finished(tmp_path):
    # At b0062a6 a Ctrl-C after "[table1] 20 claims, 4 failed, 8.1 s" left only the
    # checks whose figures were already drawn: table1's figures waited in the pool, its
    # result was never stored, and the rerun computed it again.
    import re

    # Here table4 runs in a worker (paper_checks.report.INDEPENDENT) for about ten
    # seconds, and the figures wait until that worker is free: the Ctrl-C comes while
    # this process waits for it, table1 reported finished, its figures not yet drawn.
    out = tmp_path / "out"
    argv = ("reproduce", "--only", "table1", "table4", "--quick", "--out", str(out),
            "--jobs", "2")
    cmd = Command(*argv)
    ended = re.compile(r"^\[table1\] \d+ claims, \d+ failed, ")
    cmd.wait_for(lambda: any(ended.match(line) for line in cmd.lines), timeout=300)
    cmd.interrupt()
    assert cmd.finish() == 130, cmd.stderr
    assert not any(line.startswith("[table4] ") and " claims, " in line for line in cmd.lines)
    assert (out / "checks" / "table1" / "result.json").is_file()
    stored = json.loads((out / "checks" / "table1" / "result.json").read_text())
    assert all((out / "figures" / Path(p).name).is_file() or Path(p).is_file()
               for p in stored["figures"].values())
    rerun = Command(*argv)
    assert rerun.finish(timeout=600) == 0, rerun.stderr
    assert any(line.startswith("[table1] stored result") for line in rerun.lines), rerun.stderr
