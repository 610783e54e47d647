"""Reading TOML files, and telling which kind of toolkit file one is.

Every loader (problems, scenarios, networks, sweeps) reads its file with
:func:`read_toml`, so a missing file, a directory, bytes that are not UTF-8 and a syntax
error get the same one-line :class:`~tavc_sched._errors.ModelError` naming the file
whichever command reads it. :func:`file_kind` is the one rule that tells a problem from
a scenario, a network or a sweep (``tavc validate`` and ``tavc mva`` both use it).

Only the standard library is imported here: ``tavc validate`` must start at once.
"""

from __future__ import annotations

import copy
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from tavc_sched._errors import ModelError

__all__ = ["KINDS", "FileKind", "file_kind", "kind_of_mapping", "read_toml", "problem_uses"]

FileKind = Literal["problem", "scenario", "network", "sweep", "parameters", "experiment"]

#: The kinds of file, and the top-level tables that mark each (first match wins).
KINDS: dict[str, tuple[str, ...]] = {
    "experiment": ("experiment", "claims"),
    "parameters": ("parameters", "epsilon", "softmax"),
    "sweep": ("sweep", "grid", "sample", "set", "convergence"),
    "network": ("network", "stations"),
    "scenario": ("scenario", "circuits", "extends", "robots", "arena", "learner", "events",
                 "queueing", "spatial"),
    "problem": ("problem", "machines", "jobs", "classes", "interaction"),
}


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; every way it can fail is a :class:`ModelError` naming the file.

    The rule (the problem loader's since the start): the file must exist, be a regular
    file, be UTF-8 text and parse as TOML.

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp()
    >>> read_toml(d)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: ...: is a directory, expected a TOML file
    >>> p = os.path.join(d, "bad.toml")
    >>> _ = open(p, "wb").write(b"name = '\\xff'")
    >>> read_toml(p)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: .../bad.toml: expected a UTF-8 text (TOML) file, found byte 0xff at offset 8
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ModelError("no such file", file=str(path)) from None
    except IsADirectoryError:
        raise ModelError("is a directory, expected a TOML file", file=str(path)) from None
    except PermissionError:
        raise ModelError("permission denied (cannot read the file)", file=str(path)) from None
    except OSError as exc:
        raise ModelError(f"cannot read the file: {exc.strerror or exc}", file=str(path)) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ModelError(
            f"expected a UTF-8 text (TOML) file, found byte 0x{raw[exc.start]:02x} at offset "
            f"{exc.start}", file=str(path)) from None
    try:
        return _parsed(text)
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"not valid TOML: {exc}", file=str(path)) from None


#: Parsed TOML by the text parsed. A reproduce run reads the same few model files hundreds
#: of times (every run loads its scenario, experiment and parameter files), and parsing
#: costs ten times a deep copy. Keyed by the text, an edited file is parsed again.
_PARSED: dict[str, dict[str, Any]] = {}
_PARSED_MAX = 256


def _parsed(text: str) -> dict[str, Any]:
    """``tomllib.loads(text)``, a fresh copy the caller may change."""
    data = _PARSED.get(text)
    if data is None:
        data = tomllib.loads(text)
        if len(_PARSED) >= _PARSED_MAX:
            _PARSED.pop(next(iter(_PARSED)))
        _PARSED[text] = data
    return copy.deepcopy(data)


def kind_of_mapping(data: Mapping[str, Any], *, file: str | None = None) -> FileKind:
    """The kind of a parsed file, told by its top-level tables (see :data:`KINDS`).

    Examples
    --------
    >>> kind_of_mapping({"extends": "base.toml", "learner": {"epsilon": 0.2}})
    'scenario'
    >>> kind_of_mapping({"network": {}, "stations": []})
    'network'
    >>> kind_of_mapping({"machines": [{"name": "m1"}]})
    'problem'
    >>> kind_of_mapping({})
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: cannot tell the kind of file: expected a problem ([[machines]]), scenario ([[circuits]] or extends), network ([[stations]]), sweep ([sweep]) or parameter-set ([parameters]) file
    """
    for kind, marks in KINDS.items():
        if any(k in data for k in marks):
            return kind  # type: ignore[return-value]
    raise ModelError(
        "cannot tell the kind of file: expected a problem ([[machines]]), scenario "
        "([[circuits]] or extends), network ([[stations]]), sweep ([sweep]) or parameter-set "
        "([parameters]) file",
        file=file)


def file_kind(path: str | Path) -> FileKind:
    """``"problem"``, ``"scenario"``, ``"network"``, ``"sweep"`` or ``"parameters"``: which loader reads ``path``.

    Examples
    --------
    >>> from tavc_sched.model import model_path
    >>> [file_kind(model_path(p)) for p in ("paper/table5.toml", "scenarios/base.toml",
    ...  "networks/two_queues.toml", "sweeps/discount_grid.toml")]
    ['problem', 'scenario', 'network', 'sweep']
    """
    if Path(path).suffix.lower() == ".xlsx":  # only problems come as workbooks (model.upmsp)
        return "problem"
    return kind_of_mapping(read_toml(path), file=str(path))


#: Interaction kinds whose times come from classes, not jobs: their games need no jobs.
_CLASS_BASED = ("count", "machine_count", "table", "composition")


def _count(n: int, word: str, plural: str) -> str:
    return f"{n} {word if n == 1 else plural}"


def problem_uses(problem: Any) -> tuple[str, list[str]]:
    """What a problem file holds, in words, and the commands that read it.

    A problem without jobs is a game (interaction) model: the games commands read it,
    ``classify`` names its machine environment, and ``solve``, ``gantt`` and ``evaluate``
    have nothing to schedule. ``slots`` needs count-based times.
    Jobs make it a scheduling problem; its game then exists too when every class can give
    a time (class-based kinds, or jobs in every class for ``unrelated``).

    Examples
    --------
    >>> from tavc_sched.model import load_problem, model_path
    >>> problem_uses(load_problem(model_path("paper/table5.toml")))[0]
    'a game/interaction model with 2 machines and 2 classes, no jobs: for classify, nash, response-graph, design-rewards'
    >>> problem_uses(load_problem(model_path("teaching/p2_wspt.toml")))[1]
    ['classify', 'solve', 'gantt', 'evaluate', 'nash', 'response-graph', 'design-rewards']
    """
    kind = problem.interaction.kind
    class_based = kind in _CLASS_BASED
    classes_with_jobs = {job.cls for job in problem.jobs}
    games = class_based or (problem.n > 0 and (
        kind != "unrelated" or len(classes_with_jobs) == problem.K))
    # classify reads any problem (without jobs: the machine environment only).
    uses = ["classify", *(["solve", "gantt", "evaluate"] if problem.n else [])]
    if games:
        uses += ["nash", "response-graph", "design-rewards"]
    if kind == "count":
        uses.append("slots")
    machines = _count(problem.m, "machine", "machines")
    classes = _count(problem.K, "class", "classes")
    if problem.n == 0:
        what = f"a game/interaction model with {machines} and {classes}, no jobs"
    else:
        what = (f"a scheduling problem with {machines} and {_count(problem.n, 'job', 'jobs')} "
                f"({classes})")
    return f"{what}: for {', '.join(uses)}", uses
