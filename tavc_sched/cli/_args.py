"""Argument types and output-path checks shared by every ``tavc`` subcommand.

argparse names a failing ``type=`` function in its message (``invalid _positive_int
value``), so every type here raises :class:`argparse.ArgumentTypeError` with a message
for people instead, and carries a readable ``__name__`` for the cases argparse still
prints it. Each function is one rule, stated once, so ``--jobs``, ``--seed`` and
``--trials`` mean the same in every command.

Output paths are checked before any work starts: a sweep that runs for an hour should
not fail at the end because ``--out`` names a missing directory.

This module imports nothing heavy: it runs while ``tavc --help`` builds its parser.
"""

from __future__ import annotations

import argparse
import math
import os
import re
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from tavc_sched._json import dumps, jsonable
from tavc_sched._text import plural
from tavc_sched.simulation.backends import BACKENDS

__all__ = [
    "BACKEND_NAMES",
    "IMAGE_EXTENSIONS",
    "JOBS_HELP",
    "check_out_dir",
    "check_out_file",
    "check_outputs",
    "OutputPath",
    "dumps",
    "jsonable",
    "finite_float",
    "jobs",
    "non_negative_float",
    "non_negative_int",
    "out_dir",
    "plain",
    "plain_help",
    "plural",
    "out_file",
    "positive_float",
    "positive_int",
    "seconds",
    "seed",
]

#: File extensions matplotlib's Agg canvas writes in every supported version (3.8 on;
#: newer ones add gif and avif). Spelled out so that building the parser does not import
#: matplotlib (half a second); tests/test_cli_inputs.py checks them against matplotlib.
IMAGE_EXTENSIONS = (
    "eps", "jpeg", "jpg", "pdf", "pgf", "png", "ps", "raw", "rgba", "svg", "svgz", "tif",
    "tiff", "webp",
)

#: Simulation backends, from the library's registry (which imports no simulator:
#: tests/test_cli_startup.py checks that building a parser stays light).
BACKEND_NAMES = tuple(BACKENDS)

#: The one rule for ``--jobs`` in every command, quoted in each command's help.
JOBS_HELP = ("worker processes, a positive integer (default: one per core; 1 runs in "
             "this process)")


def _named(name: str) -> Callable[[Callable], Callable]:
    """Give an argparse type a readable ``__name__`` (argparse prints it on ValueError)."""

    def deco(fn: Callable) -> Callable:
        fn.__name__ = name
        return fn

    return deco


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return value


def _integer(text: str, what: str) -> int:
    try:
        return int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None


@_named("positive integer")
def positive_int(text: str) -> int:
    """An integer >= 1 (``--trials``, ``--robots`` ...).

    Examples
    --------
    >>> positive_int("3")
    3
    >>> positive_int("abc")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a positive integer, got 'abc'
    """
    value = _integer(text, "a positive integer")
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


@_named("non-negative integer")
def non_negative_int(text: str) -> int:
    """An integer >= 0 (``mva --population``: a class may have no customers).

    Examples
    --------
    >>> non_negative_int("0")
    0
    """
    value = _integer(text, "a non-negative integer")
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}")
    return value


@_named("positive number")
def positive_float(text: str) -> float:
    """A finite number > 0 (``--hours`` ...); ``nan`` and ``inf`` are refused.

    Examples
    --------
    >>> positive_float("0.5")
    0.5
    >>> positive_float("nan")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a positive number, got 'nan'
    """
    value = _number(text, "a positive number")
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


@_named("non-negative number")
def non_negative_float(text: str) -> float:
    """A finite number >= 0 (``nash --epsilon``).

    Examples
    --------
    >>> non_negative_float("0")
    0.0
    >>> non_negative_float("-1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a finite number >= 0, got '-1'
    """
    value = _number(text, "a finite number >= 0")
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


@_named("number")
def finite_float(text: str) -> float:
    """Any finite number.

    Examples
    --------
    >>> finite_float("-2.5")
    -2.5
    """
    return _number(text, "a finite number")


@_named("seconds")
def seconds(text: str) -> float:
    """A positive finite duration in seconds; the message says the unit.

    Examples
    --------
    >>> seconds("-5")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a positive number of seconds, got -5 s
    """
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a positive number of seconds, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text} s")
    return value


@_named("seed")
def seed(text: str) -> int:
    """A random seed: a non-negative integer (numpy's ``SeedSequence`` refuses negatives).

    Examples
    --------
    >>> seed("0")
    0
    >>> seed("-1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a non-negative integer seed, got '-1'
    """
    value = _integer(text, "a non-negative integer seed")
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer seed, got {text!r}")
    return value


@_named("number of jobs")
def jobs(text: str) -> int:
    """``--jobs N``: a positive integer; leave the option out for one process per core.

    There is no ``--jobs 0`` or ``-1`` meaning "all cores": one spelling per meaning.

    Examples
    --------
    >>> jobs("2")
    2
    >>> jobs("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a positive integer number of worker processes (leave --jobs out for one per core), got '0'
    """
    what = "a positive integer number of worker processes (leave --jobs out for one per core)"
    value = _integer(text, what)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return value


# ------------------------------------------------------------------------ output paths


class OutputPath(type(Path())):  # type: ignore[misc]
    """A path the command will write (what :func:`out_file` and :func:`out_dir` return).

    The marker lets :func:`check_outputs` tell outputs from inputs in a parsed namespace,
    so one rule keeps every command from writing over a file it reads.
    """


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse a namespace whose output path is one of its input files.

    Outputs are the :class:`OutputPath` values; inputs are the other string or path
    values that name an existing file. Paths are compared after resolving symbolic
    links and ``..`` (:func:`tavc_sched._io.same_file`), so ``ln -s in.toml out.png``
    is caught too.

    Raises
    ------
    argparse.ArgumentTypeError
        ``--OPTION PATH is the input file FILE ...``.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = (d / "i.toml").write_text("x")
    >>> ns = argparse.Namespace(file=str(d / "i.toml"), write_schedule=OutputPath(d / "i.toml"))
    >>> check_outputs(ns)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: --write-schedule .../i.toml is the input file .../i.toml; write the output elsewhere
    """
    from tavc_sched._io import same_file

    values = vars(args)
    outputs = {k: v for k, v in values.items() if isinstance(v, OutputPath)}
    if not outputs:
        return
    inputs = {k: v for k, v in values.items()
              if not isinstance(v, OutputPath) and isinstance(v, str | os.PathLike)
              and os.path.isfile(v)}
    for key, out in outputs.items():
        for _, src in inputs.items():
            if same_file(out, src):
                option = "--" + key.replace("_", "-")
                raise argparse.ArgumentTypeError(
                    f"{option} {out} is the input file {src}; write the output elsewhere")


def _nearest_existing(path: Path) -> Path:
    probe = path
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    return probe


def check_out_dir(path: str | os.PathLike[str]) -> Path:
    """Check that ``path`` is, or can be created as, a writable directory.

    A missing directory is fine (commands create it, with its parents) as long as its
    nearest existing ancestor is a writable directory.

    Raises
    ------
    argparse.ArgumentTypeError
        ``cannot write DIR: ...`` saying what is in the way.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> check_out_dir(d / "new" / "store") == d / "new" / "store"
    True
    >>> (d / "f").write_text("x")
    1
    >>> check_out_dir(d / "f")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: cannot write .../f: it is an existing file, expected a directory
    """
    path = OutputPath(path)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(
            f"cannot write {path}: it is an existing file, expected a directory")
    base = _nearest_existing(path)
    if not base.is_dir():
        raise argparse.ArgumentTypeError(f"cannot write {path}: {base} is a file, not a directory")
    if not os.access(base, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"cannot write {path}: {base} is not writable")
    return path


def check_out_file(path: str | os.PathLike[str], extensions: Iterable[str] | None = None) -> Path:
    """Check that ``path`` can be written as a file with one of ``extensions``.

    The directory must exist (a typo in it should not create a tree of folders) and be
    writable; ``path`` must not be a directory; its extension (case-insensitive, without
    the dot) must be one of ``extensions`` when given.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> check_out_file(d / "g.png", IMAGE_EXTENSIONS).name
    'g.png'
    >>> check_out_file(d / "g.txt", ("png", "pdf"))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: cannot write .../g.txt: expected a file name ending in .png or .pdf
    >>> check_out_file(d / "missing" / "g.png")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: cannot write .../missing/g.png: directory .../missing does not exist
    """
    path = OutputPath(path)
    if extensions is not None:
        exts = tuple(e.lower().lstrip(".") for e in extensions)
        if path.suffix.lower().lstrip(".") not in exts:
            shown = " or ".join(f".{e}" for e in exts) if len(exts) <= 3 else (
                "one of " + ", ".join(f".{e}" for e in exts))
            raise argparse.ArgumentTypeError(
                f"cannot write {path}: expected a file name ending in {shown}")
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"cannot write {path}: it is a directory, expected a file")
    parent = path.parent
    if not parent.exists():
        raise argparse.ArgumentTypeError(f"cannot write {path}: directory {parent} does not exist")
    if not parent.is_dir():
        raise argparse.ArgumentTypeError(f"cannot write {path}: {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise argparse.ArgumentTypeError(f"cannot write {path}: permission denied")
    problem = _cannot_create_in(parent)
    if problem:
        raise argparse.ArgumentTypeError(f"cannot write {path}: {problem}")
    return path


def _cannot_create_in(directory: Path) -> str | None:
    """Why no file can be created in ``directory`` (None if one can).

    Permission bits do not tell (root may write anywhere, ``/proc`` refuses new files
    whatever its bits say), so this creates and removes a temporary file: the same
    operation an atomic write starts with.
    """
    import tempfile

    try:
        fd, name = tempfile.mkstemp(prefix=".tavc-probe-", dir=directory)
    except OSError as exc:
        return f"cannot create a file in {directory} ({exc.strerror or exc})"
    os.close(fd)
    os.unlink(name)
    return None


def out_dir() -> Callable[[str], Path]:
    """An argparse type for an output directory (see :func:`check_out_dir`).

    Examples
    --------
    >>> out_dir()("results").name
    'results'
    """

    @_named("output directory")
    def parse(text: str) -> Path:
        return check_out_dir(text)

    return parse


def out_file(extensions: Iterable[str] | None = None) -> Callable[[str], Path]:
    """An argparse type for an output file (see :func:`check_out_file`).

    Examples
    --------
    >>> out_file(("toml",))("model.toml").suffix
    '.toml'
    """
    exts = None if extensions is None else tuple(extensions)

    @_named("output file")
    def parse(text: str) -> Path:
        return check_out_file(text, exts)

    return parse


# ------------------------------------------------------------------------ text output


def human(value: Any, digits: int = 7) -> str:
    """A number (or a list or dict of numbers) rounded for people: ``digits`` significant.

    Text output uses this; ``--json`` keeps full precision.

    Examples
    --------
    >>> human(94581.28080000004)
    '94581.28'
    >>> human([0.13999999999066673, None, 2.0]), human({"high": 1.1428571428666665})
    ('[0.14, -, 2]', '{high: 1.142857}')
    """
    if value is None:
        return "-"
    if isinstance(value, bool) or isinstance(value, str):
        return str(value)
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {human(v, digits)}" for k, v in value.items()) + "}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(human(v, digits) for v in value) + "]"
    if hasattr(value, "tolist"):
        return human(value.tolist(), digits)
    try:
        x = float(value)
    except (TypeError, ValueError):
        return str(value)
    return f"{x:.{digits}g}"


_ROLE = re.compile(r":[a-z]+(?::[a-z]+)?:`~?([^`<]*?)(?:\s*<[^>]*>)?`")


def plain(text: str | None) -> str | None:
    """Help text without reStructuredText markup (docstrings feed some descriptions).

    Examples
    --------
    >>> plain("The ``tavc`` command line; see :mod:`tavc_sched.simulation.backends.spatial.calibrate`.")
    'The tavc command line; see tavc_sched.simulation.backends.spatial.calibrate.'
    >>> plain(":func:`~tavc_sched.model.kinds.file_kind`")
    'file_kind'
    """
    if not text:
        return text

    def role(m: re.Match) -> str:
        target = m.group(1)
        # ~a.b.c shows as c, as Sphinx does
        return target.rsplit(".", 1)[-1] if m.group(0).split("`")[1].startswith("~") else target

    return _ROLE.sub(role, text).replace("``", "")


def plain_help(parser: argparse.ArgumentParser) -> None:
    """Strip reStructuredText from every description and help of ``parser``, recursively."""
    parser.description = plain(parser.description)
    parser.epilog = plain(parser.epilog)
    for action in parser._actions:
        if isinstance(action.help, str):
            action.help = plain(action.help)
        if isinstance(action, argparse._SubParsersAction):
            for choice in action._choices_actions:
                choice.help = plain(choice.help)
            for sub in dict.fromkeys(action.choices.values()):
                plain_help(sub)
