"""Ctrl-C up to the last moment of a ``tavc`` process, and one command per output directory
(issue 29).

* A ``KeyboardInterrupt`` that leaves code run from a string (``exec``: dataclasses,
  namedtuple and numba build functions so) sets a CPython flag that, unreset, made the
  interpreter (run as ``python -m tavc_sched``) kill itself by SIGINT after printing the
  "interrupted" line (exit -2, not 130; seen in the Ctrl-C soak, ``tests/soak_interrupts.py``).
* A Ctrl-C after ``tavc experiment`` printed its tables, while its process still ran
  (its pool's workers shutting down at exit), was ignored: exit 0.
* Two runs with the same ``--out`` both did all the work; the second now stops at once.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from group_interrupt import PROGRESS
from subprocesses import REPO, checkout_env, default_sigint

from tavc_sched._outlock import LOCK_NAME, OutputInUse, hold_directory, release_directory

#: A tavc process whose command is interrupted inside code run from a string.
_EXEC_INTERRUPTED = textwrap.dedent("""
    import sys
    sys.argv = ["tavc", "validate", "model.toml"]   # the console script's process
    import tavc_sched.cli as cli
    from tavc_sched.simulation.batch._interrupt import NOTHING_WRITTEN, interruptible

    @interruptible(lambda args: NOTHING_WRITTEN)
    def command(args):
        exec("raise KeyboardInterrupt")   # a Ctrl-C inside a dataclass's generated code

    cli._run = command
    sys.exit(cli.console())
""")


def test_a_ctrl_c_inside_exec_code_still_exits_130_not_by_sigint(tmp_path):
    # Run with -m, as python -m tavc_sched is: runpy's caller checks the flag (with -c the
    # SystemExit ends the process before it does).
    (tmp_path / "interrupted_tavc.py").write_text(_EXEC_INTERRUPTED)
    proc = subprocess.run([sys.executable, "-m", "interrupted_tavc"], cwd=tmp_path,
                          env=checkout_env(), capture_output=True, text=True, timeout=60)
    assert proc.returncode == 130, (proc.returncode, proc.stderr)
    assert proc.stderr == "tavc validate: interrupted; nothing was written\n"


def test_a_directory_held_by_another_process_is_refused_naming_it(tmp_path):
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from tavc_sched._outlock import hold_directory;"
         f" hold_directory({str(tmp_path)!r}, 'tavc reproduce'); print('held', flush=True);"
         " time.sleep(60)"], cwd=REPO, env=checkout_env(), stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline() == "held\n"
        with pytest.raises(OutputInUse) as err:
            hold_directory(tmp_path, "tavc reproduce")
        assert str(err.value) == (f"{tmp_path} is in use by another tavc reproduce (pid "
                                  f"{holder.pid}); wait for it or use another --out")
    finally:
        holder.kill()
        holder.wait()
    hold_directory(tmp_path, "tavc reproduce")  # the kernel released the killed one's lock
    assert (tmp_path / LOCK_NAME).read_text() == f"{os.getpid()} tavc reproduce\n"
    release_directory(tmp_path)


def _tavc(*argv: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "tavc_sched", *argv], cwd=REPO,
                            env=checkout_env(), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=default_sigint)


def _wait_held(out, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    lock = out / LOCK_NAME
    deadline = time.monotonic() + timeout
    while not (lock.is_file() and lock.read_text().startswith(f"{proc.pid} ")):
        assert proc.poll() is None, proc.stderr.read()
        assert time.monotonic() < deadline
        time.sleep(0.02)


@pytest.mark.slow
@pytest.mark.parametrize("argv, command", [
    (("reproduce", "--quick", "--only", "table1", "learning"), "reproduce"),
    (("experiment", "base", "--jobs", "2", "--quiet"), "experiment"),
])
def test_a_second_run_on_the_same_out_stops_at_once_and_a_later_one_works(tmp_path, argv,
                                                                          command):
    out = tmp_path / "out"
    first = _tavc(*argv, "--out", str(out))
    _wait_held(out, first)
    start = time.monotonic()
    second = _tavc(*argv, "--out", str(out))
    _, err = second.communicate(timeout=60)
    assert second.returncode == 2, err
    assert err == (f"tavc {command}: error: {out} is in use by another tavc {command} (pid "
                   f"{first.pid}); wait for it or use another --out\n")
    assert time.monotonic() - start < 15
    assert first.poll() is None, "the first run ended before the second was refused"
    _, err = first.communicate(timeout=300)
    assert first.returncode == 0, err
    third = _tavc(*argv, "--out", str(out))
    _, err = third.communicate(timeout=300)
    assert third.returncode == 0, err


@pytest.mark.slow
def test_ctrl_c_at_any_moment_of_an_experiment_ends_with_130_while_it_runs(tmp_path):
    """20 Ctrl-Cs at random moments of ``tavc experiment base``, a third of them in its
    last half second: every one sent while the process lived ends it with 130."""
    argv = ("experiment", "base", "--jobs", "2")
    start = time.monotonic()
    full = _tavc(*argv, "--out", str(tmp_path / "full"))
    assert full.wait(300) == 0
    length = time.monotonic() - start
    rng = random.Random(29)
    outcomes = []
    for i in range(20):
        delay = (rng.uniform(length - 0.5, length + 0.05) if i % 3 == 0
                 else rng.uniform(0.05, length))
        proc = _tavc(*argv, "--out", str(tmp_path / f"run{i}"))
        time.sleep(delay)
        # Right before the signal: a command still running must end with 130. One whose
        # result is already written may be past its last line, in os._exit (a few ms the
        # signal can miss): exit 0 is right there, and only there.
        written = (tmp_path / f"run{i}" / "base" / "result.json").exists()
        alive = proc.poll() is None
        if alive:
            os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        lines = [line for line in err.splitlines() if line.strip() and not PROGRESS.match(line)]
        outcomes.append((round(delay, 2), alive, proc.returncode))
        if not alive or (written and proc.returncode == 0):
            assert proc.returncode == 0, err
            continue
        assert proc.returncode == 130, (outcomes, err)
        assert "Traceback" not in err
        assert lines[-1] == (f"tavc experiment: interrupted; finished trials are kept in "
                             f"{tmp_path / f'run{i}'}, run the same command again to resume")
        assert sum("interrupted" in line for line in lines) == 1, err
    assert sum(alive for _, alive, _ in outcomes) >= 15, outcomes


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_ctrl_c_the_garbage_collector_swallowed_is_raised_at_the_next_safe_point():
    # A soak found a run that printed "Exception ignored in: <function
    # WeakKeyDictionary...remove>" with the KeyboardInterrupt, then ran to its end and
    # exited 0: the handler had raised inside a weakref callback, where Python drops
    # exceptions, and ignored every later Ctrl-C. Here a __del__ stands for the callback.
    from tavc_sched.simulation.batch import _interrupt

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _interrupt.install_handler()

        class Drop:
            def __del__(self):
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.05)  # the handler runs here, inside __del__

        Drop()
        assert _interrupt.swallowed()
        with _interrupt.sigint_deferred() as stop, pytest.raises(KeyboardInterrupt):
            stop.check()
        assert not _interrupt.swallowed()
    finally:
        signal.signal(signal.SIGINT, previous)


def test_an_error_after_a_ctrl_c_is_the_interrupt_not_a_bug(monkeypatch, capsys):
    # The soak's one bad run of 200: a Ctrl-C 0.08 s into `tavc experiment` broke an
    # import half-way, and the next import of that module raised ImportError, reported
    # as "internal error: ImportError ... this is a bug in tavc" (exit 3).
    import tavc_sched.cli as cli
    from tavc_sched.simulation.batch import _interrupt

    def broken(args):
        _interrupt._RECEIVED[:] = [True]   # the Ctrl-C came, its interrupt went astray
        raise ImportError

    monkeypatch.setattr(cli, "_run", broken)
    assert cli.main(["validate", "x.toml"]) == 130
    err = capsys.readouterr().err
    assert "internal error" not in err and "interrupted" in err
    monkeypatch.setattr(cli, "_run", lambda args: (_ for _ in ()).throw(ImportError("x")))
    assert cli.main(["validate", "x.toml"]) == 3   # without a Ctrl-C it is a bug
    capsys.readouterr()


def test_a_finaliser_failing_after_a_ctrl_c_prints_no_traceback(capsys):
    # The soak's one bad run in the second 200: after the interrupted line, llvmlite's
    # ObjectRef.__del__ of an object the Ctrl-C left half-built printed "Exception
    # ignored ... AttributeError: ... no attribute '_as_parameter_'".
    import sys

    from tavc_sched.simulation.batch import _interrupt

    class HalfBuilt:
        def __del__(self):
            raise AttributeError("no attribute '_as_parameter_'")

    previous = sys.unraisablehook
    sys.unraisablehook = _interrupt._quiet_unraisable
    try:
        _interrupt._RECEIVED[:] = [True]
        HalfBuilt()
        assert "_as_parameter_" not in capsys.readouterr().err
        _interrupt._RECEIVED.clear()
        HalfBuilt()   # before any Ctrl-C: reported as Python reports it
        assert "_as_parameter_" in capsys.readouterr().err
    finally:
        sys.unraisablehook = previous
        _interrupt._RECEIVED.clear()
