"""The tavc command line.

Each part registers its own subcommands in its own module (``scheduling``, ``games``,
``simulation``, ``spatial``, ``sweeps``); other packages add commands through the
:data:`PLUGIN_GROUP` entry point (``tavc reproduce`` is ``paper_checks``'s). This module
only assembles them and turns what goes wrong into one line on stderr and an exit status
(:data:`EXIT_CODES`).

Building the parser imports no heavy library (pandas, matplotlib, cvxpy, numba, dask):
each command imports what it needs when it runs, so ``tavc --help`` starts at once.
"""

from __future__ import annotations

import os
import signal
import sys


def _is_console() -> bool:
    """Whether this process is the ``tavc`` command: the console script, or ``python -m
    tavc_sched`` (whose ``__main__`` imports this module)."""
    spec = getattr(sys.modules.get("__main__"), "__spec__", None)
    if getattr(spec, "name", None) == "tavc_sched.__main__":
        return True
    return bool(sys.argv) and os.path.basename(sys.argv[0]) in ("tavc", "tavc.exe")


#: The Ctrl-Cs the ``tavc`` process took outside a command: while it started (before
#: :func:`main` took over) and after the command returned (while :func:`console` winds
#: down). Recorded by :func:`_record_ctrl_c`; :func:`main` and :func:`console` end the
#: process with 130 and the one line for them.
_CAUGHT: list[int] = []


def _record_ctrl_c(signum: int, frame: object) -> None:
    _CAUGHT.append(signum)


#: The status :func:`console` returned (``None`` until it has), for :func:`_exit_now`.
_STATUS: int | None = None


def _exit_now() -> None:
    """The tavc process's last exit function: end the process here, with 130 and the
    command's one line if a Ctrl-C came since the command returned.

    Registered first, so run last: the pools' threads are joined and every other exit
    function (multiprocessing's clean-up among them) has run. What the interpreter does
    after it frees memory (0.3-0.5 s once numba and LLVM are loaded), a time in which a
    Ctrl-C could only be ignored or kill the process by SIGINT; nothing of ours is left
    to do, so the process ends at once, its output flushed.
    """
    if _STATUS is None:  # console() did not return: leave the exit to the interpreter
        return
    status = _STATUS
    if _CAUGHT and status != 130:
        if _main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        command, args = _ENDED if _ENDED is not None else ("?", None)
        _say(command, _interrupted(args))
        status = 130
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(status)


# First thing, in the tavc process only: a Ctrl-C while the rest of the command line is
# imported would print a KeyboardInterrupt traceback from the middle of an import.
if _is_console() and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
    import atexit

    signal.signal(signal.SIGINT, _record_ctrl_c)
    atexit.register(_exit_now)

import argparse  # noqa: E402 - after the handler: these imports can take a Ctrl-C
import importlib  # noqa: E402

#: Modules of this package that define ``register(subparsers)``; a missing one is skipped
#: so that the command line works while parts are still being built.
_PARTS = (
    "model",
    "scheduling",
    "games",
    "simulation",
    "mva",
    "equilibria",
    "spatial",
    "sweeps",
)

#: The entry-point group through which another package adds a ``tavc`` command: the
#: entry point's name is the command, its value a module with ``HELP`` (the line of
#: ``tavc --help``; importing the module must stay cheap) and ``register(subparsers)``.
#: ``paper_checks`` adds ``reproduce`` this way, so the toolkit never imports it.
PLUGIN_GROUP = "tavc_sched.commands"

#: Every command: the part that registers it and its one-line help, in ``--help`` order.
#: ``tavc CMD ...`` imports only CMD's part, and ``tavc --help`` is printed from this
#: table, so neither pays for importing every part (tests/test_cli_exit_codes.py checks
#: that the table matches what the parts register). A command missing here still works:
#: it is found by building the full parser.
_COMMANDS: dict[str, tuple[str, str]] = {
    "validate": ("model", "check a problem, scenario, network or sweep file (TOML)"),
    "convert": ("model", "write a problem file (TOML or UPMSP-TWCT .xlsx) as the project's TOML model"),
    "classify": ("scheduling", "α|β|γ class and known complexity of a problem file"),
    "solve": ("scheduling", "solve a problem file exactly (minimise Σ w C)"),
    "gantt": ("scheduling", "solve and draw the optimal schedule with allocation slices"),
    "evaluate": ("scheduling", "evaluate a given schedule exactly (rate semantics)"),
    "nash": ("games", "equilibria, cycles, potential and welfare of a problem's game"),
    "response-graph": ("games", "draw the better- or best-response graph"),
    "slots": ("games", "slot values, slot-optimal and equilibrium allocations, vacancies"),
    "design-rewards": ("games", "class values that make a target allocation an equilibrium"),
    "simulate": ("simulation", "simulate trials of a scenario file"),
    "experiment": ("simulation", "run one of the paper's experiments"),
    "mva": ("mva", "mean value analysis of a closed network or of a scenario's circuits"),
    "equilibria": ("equilibria", "pure equilibria, optimum and price of anarchy of a scenario"),
    "calibrate": ("spatial", "fit the queueing model to the spatial simulation"),
    "render": ("spatial", "draw the spatial simulation (Fig. 3 style)"),
    "sweep": ("sweeps", "run a parameter sweep (local processes or a Dask cluster)"),
    "results": ("sweeps", "summarise a sweep store: tables with t intervals, plots"),
}

#: Exit statuses of ``tavc`` (a public contract, printed by ``tavc --help``).
EXIT_CODES = {
    0: "done (tavc reproduce: the report is complete, whatever the verdicts)",
    1: "a required claim failed (tavc reproduce --strict)",
    2: "usage or input error (bad option, malformed or inconsistent file, unwritable output)",
    3: "internal error (a bug: please report it; TAVC_DEBUG=1 shows the traceback)",
    130: "interrupted (Ctrl-C); with --out, finished trials are kept and rerunning resumes",
}

_EPILOG = "exit codes:\n" + "\n".join(f"  {code:<4} {text}" for code, text in EXIT_CODES.items())


def _top_parser() -> tuple[argparse.ArgumentParser, argparse._SubParsersAction]:
    parser = argparse.ArgumentParser(
        prog="tavc", description=__doc__.splitlines()[0], epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    from tavc_sched import __version__

    parser.add_argument("--version", action="version", version=f"tavc {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    return parser, sub


def _plugins() -> dict[str, str]:
    """Commands other packages add (:data:`PLUGIN_GROUP`): name -> module.

    A plug-in cannot take a built-in command's name. Looking entry points up scans the
    installed packages (about 60 ms), so only ``tavc --help``, the full parser and a
    command that is not built in do it.
    """
    from importlib.metadata import entry_points

    return {ep.name: ep.value for ep in entry_points(group=PLUGIN_GROUP)
            if ep.name not in _COMMANDS}


def command_index() -> dict[str, tuple[str, str]]:
    """Every command: the module that registers it and its one-line help, in order.

    Examples
    --------
    >>> index = command_index()
    >>> index["validate"]
    ('tavc_sched.cli.model', 'check a problem, scenario, network or sweep file (TOML)')
    >>> index["reproduce"][0]
    'paper_checks.cli'
    """
    index = {name: (f"tavc_sched.cli.{part}", text) for name, (part, text) in _COMMANDS.items()}
    for name, module in _plugins().items():
        index[name] = (module, str(importlib.import_module(module).HELP))
    return index


def _index_parser() -> argparse.ArgumentParser:
    """The top-level parser for ``tavc --help``: every command listed, none imported
    (but the plug-ins' cheap modules, for their help line)."""
    parser, sub = _top_parser()
    for name, (_, help_text) in command_index().items():
        sub.add_parser(name, help=help_text)
    return parser


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Return the ``tavc`` argument parser with every part's subcommands.

    Parameters
    ----------
    command
        Register only the part that defines this command (what ``tavc CMD`` does, so
        that a command imports no other part). Default: every part.

    Examples
    --------
    >>> parser = build_parser()
    >>> parser.parse_args(["validate", "m.toml"]).command
    'validate'
    >>> sorted(build_parser("mva")._subparsers._group_actions[0].choices)
    ['mva']
    """
    parser, sub = _top_parser()
    if command in _COMMANDS:
        modules = [f"tavc_sched.cli.{_COMMANDS[command][0]}"]
    else:
        plugins = _plugins()
        modules = ([plugins[command]] if command in plugins else
                   [*(f"tavc_sched.cli.{part}" for part in _PARTS), *plugins.values()])
    for name in modules:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                raise
            continue
        module.register(sub)
    from tavc_sched.cli._args import plain_help

    plain_help(parser)  # some descriptions are docstrings: no ``markup`` in --help
    return parser


def _say(command: str, message: str) -> None:
    print(f"tavc {command}: {message}", file=sys.stderr, flush=True)


def _os_error(exc: OSError) -> str | None:
    """One line for an OS error about a user's path, or None when no path is involved."""
    name = exc.filename
    if name is None:
        return None
    if isinstance(exc, FileNotFoundError):
        return f"{name}: no such file or directory"
    if isinstance(exc, IsADirectoryError):
        return f"{name}: is a directory, expected a file"
    if isinstance(exc, NotADirectoryError):
        return f"{name}: a part of the path is not a directory"
    if isinstance(exc, PermissionError):
        return f"{name}: permission denied"
    from tavc_sched._io import OutputError

    if isinstance(exc, OutputError):
        return (f"cannot write {name}: {exc.strerror}; what was written before is kept, "
                "and a rerun with the same output resumes")
    return f"{name}: {exc.strerror or exc}"


def _run(args: argparse.Namespace) -> int:
    from tavc_sched._errors import TavcError
    from tavc_sched.cli._args import check_outputs

    command = args.command
    try:
        check_outputs(args)  # no command writes over a file it reads
    except argparse.ArgumentTypeError as exc:
        _say(command, f"error: {exc}")
        return 2
    created = False
    status: int | None = None
    try:
        created = _hold_output(args)
        status = args.func(args)
    except TavcError as exc:
        _say(command, f"error: {exc}")
        return 2
    except OSError as exc:
        if isinstance(exc, BrokenPipeError):
            raise
        line = _os_error(exc)
        if line is None:
            raise
        _say(command, f"error: {line}")
        return 2
    finally:
        if created and status is None:
            _drop_output(args.out)  # the command never ran: nothing written, no lock left
    return int(status or 0)


#: Commands whose ``--out DIR`` is a store they resume from and add to: one process at a
#: time (two would both run every trial and write over each other). ``tavc reproduce``
#: holds its directory itself (``paper_checks.report.open_output``).
_HOLD_OUT = ("simulate", "experiment", "sweep")


def _hold_output(args: argparse.Namespace) -> bool:
    """Hold the command's ``--out`` (:func:`tavc_sched._outlock.hold_directory`) for the
    rest of this process; whether the directory was created for it."""
    out = getattr(args, "out", None)
    if args.command not in _HOLD_OUT or out is None:
        return False
    from tavc_sched._outlock import hold_directory

    created = not os.path.exists(out)
    hold_directory(out, f"tavc {args.command}")
    return created


def _drop_output(out: str | os.PathLike[str]) -> None:
    """Remove a directory created only to be held, if the command wrote nothing into it."""
    from tavc_sched._outlock import LOCK_NAME, release_directory

    release_directory(out)
    try:
        if [p.name for p in os.scandir(out)] == [LOCK_NAME]:
            os.remove(os.path.join(out, LOCK_NAME))
            os.rmdir(out)
    except OSError:
        pass


def _interrupted(args: argparse.Namespace | None) -> str:
    """What the command line says when ``args``'s command is interrupted (see
    :func:`~tavc_sched.simulation.batch._interrupt.interruptible`)."""
    line = getattr(getattr(args, "func", None), "interrupted", None)
    return line(args) if callable(line) else "interrupted; nothing was written"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``tavc`` console script; returns the exit status.

    Exit statuses are :data:`EXIT_CODES`: 0 done, 1 a required claim failed, 2 usage or
    input error, 3 internal error, 130 interrupted.

    Examples
    --------
    >>> main(["validate", "no/such/file.toml"])
    2
    """
    global _ENDED
    command, args = "?", None
    from tavc_sched import _outlock
    from tavc_sched.simulation.batch._interrupt import (
        install_handler,
        received,
        stop_handling,
        swallowed,
    )

    held_before = _outlock.held()
    argv = sys.argv[1:] if argv is None else list(argv)
    first = argv[0] if argv else None
    previous = signal.getsignal(signal.SIGINT) if _main_thread() else None
    try:
        if previous is _record_ctrl_c:  # the tavc process: a Ctrl-C while it started?
            if _CAUGHT:
                command = first if first and not first.startswith("-") else command
                raise KeyboardInterrupt
            signal.signal(signal.SIGINT, signal.default_int_handler)
        install_handler()  # a Ctrl-C before a command's own handling: one line too
        if first is None or first.startswith("-"):
            parser = _index_parser()   # --help, or a usage error before any command
        else:
            parser = build_parser(first)  # unknown or untabled commands: every part
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # --help (0) or a usage error (2), already printed
            return int(exc.code or 0) if isinstance(exc.code, int) else 2
        command = args.command
        status = _run(args)
        _ENDED = (command, args)
        if swallowed() and status != 130:
            # The Ctrl-C's KeyboardInterrupt was dropped where it could not propagate
            # (the garbage collector's callbacks) and no safe point came after it.
            stop_handling()
            _say(command, _interrupted(args))
            return 130
        return status
    except KeyboardInterrupt:
        stop_handling()
        _say(command, _interrupted(args))
        return 130
    except BrokenPipeError:  # output piped into `head` and the like: stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as exc:  # a bug: one line and a way to report it, not a traceback
        if _CAUGHT or received():
            # A Ctrl-C broke an import half-way (a partly initialised module then fails
            # to import): the error is the interrupt's doing, not a bug.
            stop_handling()
            _say(command, _interrupted(args))
            return 130
        if os.environ.get("TAVC_DEBUG") == "1":
            import traceback

            traceback.print_exc()
        detail = str(exc).splitlines()[0] if str(exc) else ""
        _say(command, f"internal error: {type(exc).__name__}"
                      + (f": {detail}" if detail else ""))
        hint = "" if os.environ.get("TAVC_DEBUG") == "1" else "rerun with TAVC_DEBUG=1 for the traceback and "
        print(f"  this is a bug in tavc; {hint}report it to the tavc-sched maintainers "
              "with the command line", file=sys.stderr)
        return 3
    finally:
        # main() called in a process that goes on (tests, scripts): give SIGINT back,
        # also after an interrupted command. The console script keeps it ignored once
        # a command was interrupted: a second Ctrl-C during the exit must stay silent.
        # In the tavc process, previous is _record_ctrl_c: a Ctrl-C from now on is recorded,
        # and console() ends with 130 for it.
        ignoring = signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        if previous is not None and not (ignoring and _CONSOLE):
            signal.signal(signal.SIGINT, previous)
        if not _CONSOLE:  # main() called in a process that goes on: its --out is free again
            for directory in _outlock.held() - held_before:
                _outlock.release_directory(directory)


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


#: Whether :func:`main` runs as the console script (set by :func:`console`).
_CONSOLE = False

#: The command :func:`main` ran to its end and its arguments (for :func:`console`'s line).
_ENDED: tuple[str, argparse.Namespace] | None = None


def console() -> int:
    """The ``tavc`` console script: :func:`main`, its worker pools stopped, a quiet exit.

    Until the process ends, a Ctrl-C ends it with 130 and one line, also one that comes
    after the command printed its output: while its pools stop (:func:`_wind_down`) and
    while the interpreter runs its exit functions (:func:`_exit_now`, the last of them,
    ends the process). Meanwhile SIGINT is only recorded, never raised.
    """
    global _CONSOLE, _STATUS
    _CONSOLE = True
    status = main()
    if status != 130:
        status = _wind_down(status)
    if signal.getsignal(signal.SIGINT) is not _record_ctrl_c and _main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # no _exit_now to record it for
    _forget_keyboard_interrupt()
    _STATUS = status
    return status


def _wind_down(status: int) -> int:
    """Stop the worker pools the command left running and return the exit status: 130,
    with the command's one line, if a Ctrl-C came since the command returned.

    Left to the interpreter's exit, a pool lets each worker shut its own interpreter
    down (half a second after ``tavc experiment`` printed its tables), a time in which
    a Ctrl-C used to be ignored and the command ended with 0. Meanwhile SIGINT is only
    recorded (:func:`_record_ctrl_c`, what :func:`main` left installed).
    """
    try:
        runner = sys.modules.get("tavc_sched.simulation.batch.runner")
        if runner is not None:
            runner.stop_shared()
    except KeyboardInterrupt:  # pragma: no cover - SIGINT had Python's handler after all
        _CAUGHT.append(signal.SIGINT)
    if not _CAUGHT:
        return status
    if _main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    command, args = _ENDED if _ENDED is not None else ("?", None)
    _say(command, _interrupted(args))
    return 130


def _forget_keyboard_interrupt() -> None:
    """Make the status :func:`console` returns the process's exit status.

    CPython sets a flag when a ``KeyboardInterrupt`` leaves code run from a string
    (``exec``/``eval`` of source text: what ``dataclasses``, ``namedtuple`` and numba do
    to build functions), even when Python code then catches it, as :func:`main` does;
    after finalisation, a set flag makes the interpreter kill itself by SIGINT instead of
    exiting with the status (exit -2 after the "interrupted" line, seen in the Ctrl-C
    soak, ``tests/soak_interrupts.py``). Running a string's code resets the flag.
    """
    exec("pass")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(console())
