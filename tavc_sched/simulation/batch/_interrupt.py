"""Ctrl-C with worker processes: only the parent decides, and it stops within a bounded time.

A terminal's Ctrl-C sends SIGINT to the whole foreground process group: the ``tavc``
process and every worker process it started (a process pool's, a local Dask cluster's).
A worker that took it would print a ``KeyboardInterrupt`` traceback; one that died would
leave its pool broken, or the parent waiting for it at exit. So:

* workers never see SIGINT. They are started while this thread blocks it
  (:func:`sigint_blocked`): the signal mask is inherited through fork and exec, and a
  Ctrl-C that arrives meanwhile is not lost but delivered to this process when the block
  ends. A pool's workers also ignore it (:func:`ignore_sigint`, the pool's initializer).
* the parent stops its workers itself (:func:`stop_pool`): pending work is cancelled and
  the workers are terminated and joined within a few seconds, so nothing is left for
  the interpreter's exit to wait for.
* a command stops at the first Ctrl-C and ignores the next ones (:func:`install_handler`,
  :func:`interruptible`): a second Ctrl-C during the clean-up or the interpreter's exit
  would otherwise print a traceback or "Exception ignored in ..." instead of the one line.

``cli/__init__.py`` can call :func:`install_handler` first thing and :func:`stop_handling`
in its own ``except KeyboardInterrupt`` for the commands that are not wrapped here.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the command line imports this module: no multiprocessing at start-up
    from concurrent.futures import ProcessPoolExecutor

__all__ = [
    "INTERRUPTED",
    "ignore_sigint",
    "watch_parent",
    "sigint_blocked",
    "sigint_ignored",
    "sigint_deferred",
    "stop_pool",
    "install_handler",
    "stop_handling",
    "interruptible",
    "kept_message",
    "NOTHING_WRITTEN",
]

#: Exit status of an interrupted command (128 + SIGINT, what shells report).
INTERRUPTED = 130

#: What an interrupted command that stores nothing says.
NOTHING_WRITTEN = "nothing was written"


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _exit_with_parent(parent: int, every_s: float = 1.0) -> None:
    """Exit this process soon after ``parent`` dies (a watchdog thread's loop).

    A parent killed outright (SIGTERM, SIGKILL, a crash) cannot stop its workers; an
    orphan is adopted by another process, so a changed parent id means the parent is gone.
    """
    import os
    import time

    while True:
        time.sleep(every_s)
        if os.getppid() != parent:
            os._exit(1)


def watch_parent() -> None:
    """Start a daemon thread that ends this worker once the process that started it dies.

    Examples
    --------
    >>> watch_parent()   # in the main process: no parent process of multiprocessing's
    """
    import multiprocessing

    parent = multiprocessing.parent_process()
    if parent is None or parent.pid is None:
        return
    threading.Thread(target=_exit_with_parent, args=(parent.pid,), daemon=True,
                     name="tavc-parent-watchdog").start()


def ignore_sigint() -> None:
    """Ignore SIGINT in this process, and end it when its parent dies (the initializer of
    every worker pool: :func:`watch_parent`).

    Examples
    --------
    >>> import subprocess, sys
    >>> code = "from tavc_sched.simulation.batch._interrupt import *; import signal; " \\
    ...        "ignore_sigint(); print(signal.getsignal(signal.SIGINT) is signal.SIG_IGN)"
    >>> subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout
    'True\\n'
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    watch_parent()


@contextlib.contextmanager
def sigint_blocked() -> Iterator[None]:
    """Hold back SIGINT in this thread while worker processes (or their threads) start.

    Processes and threads started inside inherit the blocked mask and so never take
    the Ctrl-C meant for this process; a Ctrl-C that arrives inside is delivered when
    the block ends (a ``KeyboardInterrupt`` raised at the end of the ``with``). Does
    nothing outside the main thread or where ``pthread_sigmask`` does not exist.

    Examples
    --------
    >>> with sigint_blocked():
    ...     signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, [])
    True
    >>> signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, [])
    False
    """
    if not hasattr(signal, "pthread_sigmask") or not _main_thread():
        yield
        return
    # The first process started with spawn starts multiprocessing's resource tracker,
    # and starting it *unblocks* SIGINT in the thread that does so; with the tracker
    # running first, the block holds.
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    # The mask holds the signal back from this thread (and from what it starts), but a
    # thread that does not block it (a BLAS library's, started at import) can still take
    # it, and Python then runs its handler in this thread: in the middle of starting a
    # worker, whose pipe would be left half written. So the handler is deferred too.
    previous = signal.getsignal(signal.SIGINT)
    caught: list[int] = []
    if callable(previous):
        signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
        if callable(previous):
            signal.signal(signal.SIGINT, previous)
            if caught:  # the Ctrl-C that came meanwhile, handled as it would have been
                previous(signal.SIGINT, None)


@contextlib.contextmanager
def sigint_ignored() -> Iterator[None]:
    """Ignore SIGINT inside (a clean-up that must finish), then restore the handler.

    Examples
    --------
    >>> with sigint_ignored():
    ...     signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    True
    """
    if not _main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class _Deferred:
    """What :func:`sigint_deferred` yields: whether a Ctrl-C came, and a safe point."""

    def __init__(self) -> None:
        self.caught = False

    def check(self) -> None:
        """Raise ``KeyboardInterrupt`` here if a Ctrl-C came since the block began, or
        if the command's first Ctrl-C was swallowed (see :func:`_first_interrupt`)."""
        if self.caught:
            raise KeyboardInterrupt
        if _SWALLOWED:
            _SWALLOWED.clear()
            raise KeyboardInterrupt


@contextlib.contextmanager
def sigint_deferred() -> Iterator[_Deferred]:
    """Turn a Ctrl-C into a flag, raised as ``KeyboardInterrupt`` only at safe points.

    Python raises ``KeyboardInterrupt`` wherever the main thread happens to be, also
    inside ``threading`` and ``concurrent.futures`` code that holds a lock: a Ctrl-C
    that lands in ``concurrent.futures.wait`` can leave a waiter's lock held and the
    waiter registered on the futures, and the pool's manager thread then blocks for
    ever on that lock when it fails those futures, and the interpreter's exit blocks on
    the manager thread (a hang after the "interrupted" line, seen in CI). Inside this
    block the handler only records the Ctrl-C; the code waits with a timeout and calls
    :meth:`_Deferred.check` between waits. A later Ctrl-C is ignored, as
    :func:`install_handler`'s handler does; on leaving, the previous handler comes back
    (SIGINT stays ignored if that handler would have ignored it from now on). Does
    nothing outside the main thread, or where SIGINT is ignored or has the default
    action.

    Examples
    --------
    >>> import os
    >>> previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    >>> with sigint_deferred() as deferred:
    ...     os.kill(os.getpid(), signal.SIGINT)     # nothing is raised here ...
    ...     deferred.caught
    True
    >>> try:
    ...     deferred.check()                        # ... but here
    ... except KeyboardInterrupt:
    ...     print("interrupted")
    interrupted
    >>> signal.getsignal(signal.SIGINT) is signal.default_int_handler
    True
    >>> _ = signal.signal(signal.SIGINT, previous)
    """
    deferred = _Deferred()
    previous = signal.getsignal(signal.SIGINT) if _main_thread() else None
    if not callable(previous):
        yield deferred
        return

    def record(signum: int, frame: Any) -> None:
        deferred.caught = True
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    signal.signal(signal.SIGINT, record)
    try:
        yield deferred
    finally:
        ignoring = deferred.caught and previous is _first_interrupt
        signal.signal(signal.SIGINT, signal.SIG_IGN if ignoring else previous)


def stop_pool(pool: ProcessPoolExecutor, timeout: float = 5.0) -> None:
    """Cancel a process pool's pending work and end its workers, in about ``timeout`` s.

    How, given how ``concurrent.futures`` (3.11) shuts a pool down:

    * the workers are taken out of the pool's table before anything else, so its
      manager thread never sends them a stop message (written after the last reader
      died, it would print a broken-pipe traceback);
    * the manager thread cancels the pending futures itself (``cancel_futures``);
      a future cancelled here would make it raise ``InvalidStateError: CANCELLED``
      when it fails the running ones;
    * the workers are terminated and joined; the manager thread, still waiting for
      their results, then reads end-of-file once this process closes its end of the
      result pipe, fails the running futures (``BrokenProcessPool``) and exits, so
      the interpreter's exit does not wait for it.

    Examples
    --------
    >>> import multiprocessing
    >>> from concurrent.futures import ProcessPoolExecutor
    >>> pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"))
    >>> stop_pool(pool)
    >>> pool.submit(abs, -1)
    Traceback (most recent call last):
    ...
    RuntimeError: cannot schedule new futures after shutdown
    """
    table = getattr(pool, "_processes", None) or {}
    workers = list(table.values())
    table.clear()
    manager = getattr(pool, "_executor_manager_thread", None)
    results = getattr(pool, "_result_queue", None)
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in workers:
        if proc.is_alive():
            proc.terminate()
    for proc in workers:
        proc.join(timeout)
        if proc.is_alive():  # pragma: no cover - a worker that ignores SIGTERM
            proc.kill()
            proc.join(timeout)
    if manager is not None and manager.is_alive() and manager is not threading.current_thread():
        writer = getattr(results, "_writer", None)
        if writer is not None:
            writer.close()
        manager.join(timeout)


#: Set when the command's first Ctrl-C raised its ``KeyboardInterrupt``, until the command
#: takes it (:func:`stop_handling`). Python drops an exception raised where it cannot propagate
#: (a weakref callback or ``__del__`` run by the garbage collector: "Exception ignored
#: in ..."), and the later Ctrl-Cs are ignored: the command then ran to its end and
#: exited 0 (seen in a soak of group interrupts). The next safe point of a long wait
#: (:meth:`_Deferred.check`) raises it again.
_SWALLOWED: list[bool] = []
#: Set when the command's first Ctrl-C came (cleared when a command starts): an error
#: raised after it, by an import it broke half-way, is the interrupt's, not a bug.
_RECEIVED: list[bool] = []


def _first_interrupt(signum: int, frame: Any) -> None:
    # Ignore the next ones before raising: nothing can interrupt the clean-up.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _SWALLOWED[:] = [True]
    _RECEIVED[:] = [True]
    raise KeyboardInterrupt


def _quiet_unraisable(unraisable: Any) -> None:
    """``sys.unraisablehook`` of a command: a dropped ``KeyboardInterrupt`` is the
    Ctrl-C :data:`_SWALLOWED` keeps (no "Exception ignored" traceback for it), and so is
    what a finaliser raises once a Ctrl-C came: an object the interrupt left half-built
    fails in its ``__del__`` (llvmlite's ``ObjectRef``: "no attribute '_as_parameter_'",
    found by the soak). Before any Ctrl-C, a dropped exception is reported as Python
    reports it."""
    if isinstance(unraisable.exc_value, KeyboardInterrupt) or _RECEIVED:
        return
    sys.__unraisablehook__(unraisable)


def received() -> bool:
    """Whether the command took a Ctrl-C (whatever became of its ``KeyboardInterrupt``)."""
    return bool(_RECEIVED)


def swallowed() -> bool:
    """Whether a Ctrl-C raised its ``KeyboardInterrupt`` and nothing took it (dropped
    where it could not propagate): the command must still end as interrupted."""
    return bool(_SWALLOWED)


def install_handler() -> None:
    """Make the first Ctrl-C raise ``KeyboardInterrupt`` and every later one do nothing.

    Only when SIGINT has Python's default handler: a process started with SIGINT
    ignored (a shell's background job) stays so.

    Examples
    --------
    >>> previous = signal.getsignal(signal.SIGINT)
    >>> install_handler()
    >>> signal.getsignal(signal.SIGINT) in (_first_interrupt, previous)
    True
    >>> _ = signal.signal(signal.SIGINT, previous)
    """
    _SWALLOWED.clear()  # a new command (main() called again in one process)
    _RECEIVED.clear()
    if _main_thread() and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _first_interrupt)
        if sys.unraisablehook is sys.__unraisablehook__:
            sys.unraisablehook = _quiet_unraisable


def stop_handling() -> None:
    """Ignore SIGINT from now on (the command is stopping; called when it was interrupted)."""
    _SWALLOWED.clear()  # the interrupt was taken
    if _main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def kept_message(out: Any) -> str:
    """What an interrupted run of trials kept, given its ``--out`` (``None``: none).

    Examples
    --------
    >>> kept_message(None)
    'nothing was kept (trials are stored only with --out DIR, and rerunning with the same --out resumes)'
    >>> kept_message("runs")
    'finished trials are kept in runs, run the same command again to resume'
    """
    if out is None:
        return ("nothing was kept (trials are stored only with --out DIR, and rerunning with "
                "the same --out resumes)")
    return f"finished trials are kept in {out}, run the same command again to resume"


def interruptible(kept: Callable[[argparse.Namespace], str]) -> Callable:
    """Decorate a command's function: Ctrl-C ends it with one line on stderr and exit 130.

    ``kept(args)`` says what the interrupted command left behind (see
    :func:`kept_message`); the line is ``tavc COMMAND: interrupted; <kept>``.

    Examples
    --------
    >>> @interruptible(lambda args: NOTHING_WRITTEN)
    ... def command(args):
    ...     raise KeyboardInterrupt
    >>> previous = signal.getsignal(signal.SIGINT)
    >>> import contextlib, io
    >>> err = io.StringIO()
    >>> with contextlib.redirect_stderr(err):
    ...     status = command(argparse.Namespace(command="mva"))
    >>> status, err.getvalue()
    (130, 'tavc mva: interrupted; nothing was written\\n')
    >>> _ = signal.signal(signal.SIGINT, previous)
    """
    def wrap(func: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
        @functools.wraps(func)
        def run(args: argparse.Namespace) -> int:
            previous = signal.getsignal(signal.SIGINT) if _main_thread() else None
            install_handler()
            try:
                status = func(args)
            except KeyboardInterrupt:
                stop_handling()  # the command is over: no second Ctrl-C can cut this short
                print(f"tavc {args.command}: interrupted; {kept(args)}", file=sys.stderr,
                      flush=True)
                return INTERRUPTED
            if previous is not None:  # main() called in a process that goes on
                signal.signal(signal.SIGINT, previous)
            return status

        # What the command line says for a Ctrl-C that comes after the command returned
        # but before the process ended (``tavc_sched.cli.console``).
        run.interrupted = lambda args: f"interrupted; {kept(args)}"  # type: ignore[attr-defined]
        return run

    return wrap
