"""Ctrl-C as a terminal sends it: SIGINT to a command's whole process group.

Helpers of ``test_cli_experiment_interrupt.py`` and ``test_cli_sweep_interrupt.py``. The
command runs in a session of its own (``start_new_session``), so the test can signal
its process group (the ``tavc`` process and every worker it started) without signalling
pytest; SIGINT is reset to its default in the child, because a parent that ignores it
(a background job) would pass the ignored signal on and make the test meaningless. The
child imports this checkout (``python -m tavc_sched`` run from the repository root).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

from subprocesses import REPO, checkout_env, default_sigint

#: A progress line of the trial runner or the sweep (``label done/total [###...] ...``).
PROGRESS = re.compile(r"^\S+ \d+/\d+ \[[#.]*\] ")


def _group_members(pgid: int) -> list[tuple[int, str, str]]:
    """``(pid, state, command line)`` of the processes of process group ``pgid``."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        # Fields after the parenthesised command name: state, ppid, pgrp, ...
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[2]) == pgid:
            out.append((int(entry.name), fields[0], cmdline))
    return out


class Command:
    """A ``tavc`` command in its own process group, its stderr collected line by line."""

    def __init__(self, *argv: str) -> None:
        env = checkout_env()
        self.argv = argv
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "tavc_sched", *argv], cwd=REPO, env=env,
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            start_new_session=True, preexec_fn=default_sigint)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stderr:
            self.lines.append(line.rstrip("\n"))

    @property
    def stderr(self) -> str:
        return "\n".join(self.lines)

    def workers(self) -> list[int]:
        """Live worker processes (multiprocessing's spawned children) of the command."""
        return [pid for pid, state, cmd in _group_members(self.proc.pid)
                if state != "Z" and "spawn_main" in cmd]

    def wait_for(self, condition: Callable[[], bool], timeout: float = 120.0) -> None:
        """Poll ``condition`` until it holds; fail if the command ends or time runs out."""
        deadline = time.monotonic() + timeout
        while not condition():
            assert self.proc.poll() is None, (
                f"the command ended (status {self.proc.returncode}) before it could be "
                f"interrupted:\n{self.stderr}")
            assert time.monotonic() < deadline, f"timed out waiting:\n{self.stderr}"
            time.sleep(0.02)

    def interrupt(self, *, again_after: float | None = None) -> None:
        """Ctrl-C: SIGINT to the whole group; ``again_after`` seconds later a second one."""
        os.killpg(self.proc.pid, signal.SIGINT)
        if again_after is not None:
            time.sleep(again_after)
            try:
                os.killpg(self.proc.pid, signal.SIGINT)
            except ProcessLookupError:  # it was quicker than the second Ctrl-C
                pass

    def finish(self, timeout: float = 60.0) -> int:
        """Wait for the command (failing on a hang) and return its exit status."""
        try:
            status = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
            raise AssertionError(f"no exit within {timeout} s of Ctrl-C (hang):\n"
                                 f"{self.stderr}") from None
        self._reader.join(10)
        return status

    def messages(self) -> list[str]:
        """Stderr lines that are not progress lines."""
        return [line for line in self.lines if line.strip() and not PROGRESS.match(line)]

    def leftovers(self, grace: float = 10.0) -> list[str]:
        """Processes of the group still alive (zombies excepted) ``grace`` s after exit."""
        deadline = time.monotonic() + grace
        while True:
            alive = [cmd for _, state, cmd in _group_members(self.proc.pid) if state != "Z"]
            if not alive or time.monotonic() > deadline:
                return alive
            time.sleep(0.1)


def assert_one_line_exit_130(cmd: Command, line: str) -> None:
    """What a user must see after Ctrl-C: exit 130, ``line`` alone, nothing left running."""
    status = cmd.finish()
    assert status == 130, f"exit {status}:\n{cmd.stderr}"
    assert "Traceback" not in cmd.stderr and "Exception ignored" not in cmd.stderr, cmd.stderr
    assert cmd.messages() == [line], cmd.stderr
    assert cmd.leftovers() == []
