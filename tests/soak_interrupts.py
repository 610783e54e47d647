"""Soak test of Ctrl-C: many group interrupts at random moments, under load (issue 29).

Not part of the test suite (it runs for a quarter of an hour); run it by hand::

    .venv/bin/python tests/soak_interrupts.py --runs 200

Each run starts one of the commands below in a session of its own (as a terminal
starts a foreground job), waits a random time, checks that the process is still alive
and sends SIGINT to its whole process group (the ``tavc`` process and every worker, as
a terminal's Ctrl-C does). Meanwhile ``--load`` CPU-bound processes keep the cores busy,
so the interrupts land at moments a quiet machine rarely shows (workers starting,
a pool shutting down, the interpreter exiting). Every run must end

* with exit 130, or 0 if it had finished before the signal (the process was gone);
* within ``--hang`` seconds of the Ctrl-C (else a hang: the group is killed);
* with no crash (exit by a signal, "Fatal Python error": ``PYTHONFAULTHANDLER`` is set
  so that a segfault prints the Python stacks), no traceback, no "Exception ignored",
  no "leaked semaphore" warning, and nothing of its group left running;
* interrupted, with one ``tavc CMD: interrupted; ...`` line, the last of its stderr.

The commands: ``tavc reproduce --quick`` into a fresh directory and into one that
earlier interrupted runs left (resumed), ``tavc experiment base --out DIR`` and
``tavc sweep models/sweeps/discount_grid.toml --out DIR`` (both resumed from the
previous run's directory until one finishes). The tally is printed at the end (and
the output of every bad run); the exit status is 1 if any run was bad.
"""

from __future__ import annotations

import argparse
import collections
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from subprocesses import REPO, checkout_env, default_sigint  # noqa: E402

#: The commands, by name: (arguments after ``tavc`` with ``{out}`` for the directory,
#: whether each run gets a fresh directory, a first guess of a full run's seconds).
COMMANDS: dict[str, tuple[tuple[str, ...], bool, float]] = {
    "reproduce-fresh": (("reproduce", "--quick", "--out", "{out}"), True, 14.0),
    "reproduce-resumed": (("reproduce", "--quick", "--out", "{out}"), False, 14.0),
    "experiment": (("experiment", "base", "--out", "{out}"), False, 5.0),
    "sweep": (("sweep", "models/sweeps/discount_grid.toml", "--out", "{out}"), False, 7.0),
}

#: The last line of an interrupted command.
INTERRUPTED_LINE = re.compile(r"^tavc [\w-]+: interrupted; \S")

#: What no run may print.
BAD_TEXT = {
    "traceback": ("Traceback (most recent call last)", "Exception ignored"),
    "crash": ("Fatal Python error", "Segmentation fault", "core dumped"),
    "leaked": ("leaked semaphore", "leaked shared_memory"),
}


@dataclass
class Run:
    """One interrupted (or finished) run and what it showed."""

    number: int
    command: str
    delay: float
    signalled: bool = False
    status: int | None = None
    seconds_after: float = 0.0
    problems: list[str] = field(default_factory=list)
    stderr: str = ""


def _group_alive(pgid: int) -> list[str]:
    """Command lines of the live (not zombie) processes of process group ``pgid``."""
    alive = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except (OSError, IndexError):
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            alive.append(cmd)
    return alive


def _load(n: int) -> list[subprocess.Popen]:
    """``n`` CPU-bound processes (the other work of a busy machine)."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"],
                             start_new_session=True) for _ in range(n)]


def _problems(run: Run, leftovers: list[str]) -> list[str]:
    """What is wrong with a finished run (empty: nothing)."""
    found = []
    if run.status is None:
        found.append("hang")
    elif run.status < 0:
        found.append(f"crash: killed by {signal.Signals(-run.status).name}")
    for kind, needles in BAD_TEXT.items():
        if any(n in run.stderr for n in needles):
            found.append(kind)
    if leftovers:
        found.append(f"left running: {leftovers}")
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    said = [line for line in lines if INTERRUPTED_LINE.match(line)]
    if run.status == 130:
        if len(said) != 1 or lines[-1] != said[0]:
            found.append("not one 'interrupted' line, the last")
    elif run.status == 0:
        if run.signalled:
            found.append("exit 0 after a Ctrl-C sent while it ran")
        if said:
            found.append("exit 0 but an 'interrupted' line")
    elif run.status is not None and run.status >= 0:
        found.append(f"exit {run.status}")
    return found


def soak_one(number: int, command: str, out: Path, delay: float, hang_s: float) -> Run:
    """Start ``command`` into ``out``, Ctrl-C it after ``delay`` s if it still runs."""
    argv, _, _ = COMMANDS[command]
    argv = [a.replace("{out}", str(out)) for a in argv]
    run = Run(number, command, delay)
    env = checkout_env(PYTHONFAULTHANDLER="1")
    with tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen([sys.executable, "-m", "tavc_sched", *argv], cwd=REPO, env=env,
                                stdout=subprocess.DEVNULL, stderr=err, text=True,
                                start_new_session=True, preexec_fn=default_sigint)
        deadline = time.monotonic() + delay
        while proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        sent = time.monotonic()
        if proc.poll() is None:  # alive right before the signal: it must end with 130
            os.killpg(proc.pid, signal.SIGINT)
            run.signalled = True
        try:
            run.status = proc.wait(hang_s if run.signalled else 600.0)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        run.seconds_after = time.monotonic() - sent
        leftovers = []
        end = time.monotonic() + 10.0
        while time.monotonic() < end:
            leftovers = _group_alive(proc.pid)
            if not leftovers:
                break
            time.sleep(0.1)
        for _ in leftovers[:1]:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        err.seek(0)
        run.stderr = err.read()
    run.problems = _problems(run, leftovers)
    return run


def main(argv: list[str] | None = None) -> int:
    """Run the soak and print its tally; 1 if any run was bad."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200, help="interrupted runs (default 200)")
    parser.add_argument("--load", type=int, default=1,
                        help="CPU-bound processes running meanwhile (default 1)")
    parser.add_argument("--hang", type=float, default=30.0,
                        help="seconds after the Ctrl-C that count as a hang (default 30)")
    parser.add_argument("--only", nargs="+", choices=sorted(COMMANDS), default=sorted(COMMANDS),
                        help="soak only these commands")
    parser.add_argument("--earliest", type=float, default=0.03,
                        help="earliest Ctrl-C, seconds after the start (default 0.03: before, "
                             "the interpreter starts and no tavc code runs yet; a Ctrl-C "
                             "there kills it by SIGINT as it would any program)")
    parser.add_argument("--seed", type=int, default=None, help="random seed of the moments")
    parser.add_argument("--keep", type=Path, default=None,
                        help="directory for the runs' outputs (default: a temporary one)")
    args = parser.parse_args(argv)
    rng = random.Random(args.seed)
    work = Path(tempfile.mkdtemp(prefix="tavc-soak-", dir=args.keep))
    full = {name: COMMANDS[name][2] for name in args.only}  # a full run's seconds, learnt
    outs: dict[str, Path] = {}
    tally: collections.Counter[str] = collections.Counter()
    bad: list[Run] = []
    load = _load(args.load)
    start = time.monotonic()
    try:
        for number in range(1, args.runs + 1):
            command = args.only[(number - 1) % len(args.only)]
            fresh = COMMANDS[command][1]
            if fresh or command not in outs:
                outs[command] = work / f"{command}-{number:04d}"
            began = time.monotonic()
            run = soak_one(number, command, outs[command], rng.uniform(args.earliest, full[command]),
                           args.hang)
            if run.status == 0:  # it finished: its length is learnt, the next starts afresh
                full[command] = max(full[command] * 0.5, time.monotonic() - began)
                shutil.rmtree(outs.pop(command), ignore_errors=True)
            elif fresh:
                shutil.rmtree(outs.pop(command), ignore_errors=True)
            tally[f"command {command}"] += 1
            tally[f"exit {run.status if run.status is not None else 'none (hang)'}"] += 1
            tally["signalled while running" if run.signalled else "finished before the signal"] += 1
            for kind in {problem.split(":")[0] for problem in run.problems}:
                tally[f"problem {kind}"] += 1
            if run.problems:
                bad.append(run)
            state = "BAD " + "; ".join(run.problems) if run.problems else "ok"
            print(f"{number:4d} {command:18s} Ctrl-C at {run.delay:5.2f} s "
                  f"{'sent' if run.signalled else 'late'} exit {run.status} "
                  f"{run.seconds_after:5.2f} s later: {state}", flush=True)
    finally:
        for proc in load:
            proc.kill()
            proc.wait()
        shutil.rmtree(work, ignore_errors=True)
    elapsed = time.monotonic() - start
    for run in bad:
        print(f"\n--- run {run.number} ({run.command}, Ctrl-C at {run.delay:.2f} s): "
              f"{'; '.join(run.problems)}\n{run.stderr}")
    runs = sum(v for k, v in tally.items() if k.startswith("command "))
    print(f"\n{runs} runs in {elapsed:.0f} s ({args.load} CPU-bound processes meanwhile)")
    for key in sorted(tally):
        print(f"  {key}: {tally[key]}")
    for kind, label in (("crash", "crashes"), ("hang", "hangs"), ("traceback", "tracebacks"),
                        ("leaked", "leaked-semaphore warnings")):
        print(f"  {label}: {tally[f'problem {kind}']}")
    print(f"  bad runs: {len(bad)}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
