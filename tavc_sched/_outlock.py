"""One command at a time per output directory: an ``flock`` held for the command's run.

Two ``tavc reproduce --out DIR`` (or ``tavc experiment``, ``tavc simulate``, ``tavc sweep``
with the same ``--out``) at once would both run every trial and write over each other's
stores. The first takes an exclusive ``fcntl.flock`` on ``DIR/.tavc.lock`` and keeps it
until it exits: the kernel releases it when the process ends, however it ends (Ctrl-C,
a crash, ``kill -9``), so a stale lock never blocks a rerun. The second fails at once
with :class:`OutputInUse`, naming the holder's command and pid (written into the file).

Within one process a directory is held once: taking it again (a second run of ``main``
in a test, ``reproduce`` calling ``run_trials`` below it) succeeds.
"""

from __future__ import annotations

import os
from pathlib import Path

from tavc_sched._errors import TavcError

__all__ = ["LOCK_NAME", "OutputInUse", "hold_directory", "release_directory", "held"]

#: The lock file in an output directory.
LOCK_NAME = ".tavc.lock"

#: Directories this process holds: resolved path -> open file descriptor.
_HELD: dict[str, int] = {}


class OutputInUse(TavcError):
    """Another process holds the output directory (exit status 2)."""


def _key(directory: Path) -> str:
    return str(directory.resolve())


def held() -> set[str]:
    """The directories this process holds (resolved paths).

    Examples
    --------
    >>> isinstance(held(), set)
    True
    """
    return set(_HELD)


def hold_directory(directory: str | os.PathLike[str], command: str) -> None:
    """Hold ``directory`` (created if missing) for this process, or raise :class:`OutputInUse`.

    Parameters
    ----------
    directory
        The output directory.
    command
        What holds it, for the other process's message (``"tavc reproduce"``).

    Raises
    ------
    OutputInUse
        Another process holds it: ``DIR is in use by another tavc reproduce (pid N);
        wait for it or use another --out``.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     hold_directory(d, "tavc reproduce")
    ...     hold_directory(d, "tavc reproduce")   # this process holds it already
    ...     (Path(d) / LOCK_NAME).read_text().split()[0] == str(os.getpid())
    ...     release_directory(d)
    True
    """
    import fcntl

    path = Path(directory)
    key = _key(path) if path.exists() else None
    if key is not None and key in _HELD:
        return
    path.mkdir(parents=True, exist_ok=True)
    key = _key(path)
    fd = os.open(path / LOCK_NAME, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = _holder(fd)
        os.close(fd)
        raise OutputInUse(f"{directory} is in use by another {holder}; wait for it or use "
                          "another --out") from None
    except BaseException:
        os.close(fd)
        raise
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()} {command}\n".encode(), 0)
    _HELD[key] = fd


def _holder(fd: int) -> str:
    """``COMMAND (pid N)`` of the process that holds the lock file ``fd``."""
    try:
        pid, _, command = os.pread(fd, 200, 0).decode(errors="replace").strip().partition(" ")
    except OSError:
        pid, command = "", ""
    command = command or "tavc command"
    return f"{command} (pid {pid})" if pid.isdigit() else command


def release_directory(directory: str | os.PathLike[str]) -> None:
    """Release a directory this process holds (nothing if it holds none).

    Examples
    --------
    >>> release_directory("no/such/directory")
    """
    path = Path(directory)
    fd = _HELD.pop(_key(path), None) if path.exists() else None
    if fd is not None:
        os.close(fd)  # closing the last descriptor of the open file releases the flock
