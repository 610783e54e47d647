"""Simulation scenarios: arena, circuits, robots, learner, events and backend parameters.

A scenario is read from TOML (``load_scenario``) or built from a mapping
(``Scenario.from_mapping``) and validated strictly: an unknown key, a wrong type, a NaN
or a name that refers to nothing raises :class:`~tavc_sched._errors.ModelError` naming
the file and the dotted key. ``docs/scenario-format.md`` lists every key.

``extends = "base.toml"`` (a path relative to the extending file) deep-merges the
extending file over the base: tables merge key by key, arrays (``circuits``, ``robots``,
``events``, coordinates) are replaced as a whole.
"""

from __future__ import annotations

import copy
import functools
import importlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tavc_sched._errors import ModelError
from tavc_sched.simulation._validate import (
    _check_keys,
    _integer,
    _number,
    _string,
    _table,
)
from tavc_sched.simulation.learners import EXPLORATIONS, LearnerSpec, learner_kinds, validate_params
from tavc_sched.simulation.limits import (
    MAX_ARENA_M,
    MAX_HOURS,
    MAX_ROBOTS,
    MAX_SNAPSHOTS,
    MAX_VALUE,
    SPEED_RANGE,
    check_trial_size,
)

__all__ = [
    "Arena",
    "Circuit",
    "RobotSpec",
    "LearnerSpec",
    "Event",
    "Scenario",
    "load_scenario",
    "read_toml",
    "EVENT_KINDS",
    "EXPLORATIONS",
]

#: The kinds of events a scenario may schedule during a trial.
EVENT_KINDS = ("remove_robot", "add_robot", "set_value")

_TOP_KEYS = frozenset(
    {"scenario", "arena", "circuits", "robots", "learner", "events", "queueing", "spatial"}
)


# --------------------------------------------------------------------------- validation helpers


def _speed(value: Any, *, file: str | None, key: str) -> float:
    return _number(value, file=file, key=key, minimum=SPEED_RANGE[0], maximum=SPEED_RANGE[1])


def _point(value: Any, *, file: str | None, key: str, arena: Arena) -> tuple[float, float]:
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise ModelError(f"expected [x, y] in metres, got {value!r}", file=file, key=key)
    x = _number(value[0], file=file, key=f"{key}[0]", minimum=0.0, maximum=arena.width)
    y = _number(value[1], file=file, key=f"{key}[1]", minimum=0.0, maximum=arena.height)
    return (x, y)


# --------------------------------------------------------------------------- dataclasses


@dataclass(frozen=True)
class Arena:
    """The rectangle ``[0, width] x [0, height]`` in metres (paper: 12 m x 8 m)."""

    width: float = 12.0
    height: float = 8.0

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            _number(getattr(self, name), file=None, key=f"arena.{name}", minimum=0.0, strict=True,
                    maximum=MAX_ARENA_M)


@dataclass(frozen=True)
class Circuit:
    """A source/sink pair; a traversal of it earns ``value`` (the paper's ``w``)."""

    name: str
    value: float
    source: tuple[float, float]
    sink: tuple[float, float]

    def __post_init__(self) -> None:
        _string(self.name, file=None, key="circuits.name")
        _number(self.value, file=None, key=f"circuits.{self.name}.value", minimum=0.0,
                maximum=MAX_VALUE)


@dataclass(frozen=True)
class RobotSpec:
    """A robot present from the start.

    ``start`` is the circuit at whose sink the robot stands at time 0 (its "last target"
    for the ``h:l`` state); ``group`` labels heterogeneous groups (``fast``/``slow``).
    """

    name: str
    speed: float
    group: str | None = None
    start: str | None = None

    def __post_init__(self) -> None:
        _string(self.name, file=None, key="robots.name")
        _speed(self.speed, file=None, key=f"robots.{self.name}.speed")


@dataclass(frozen=True)
class Event:
    """Something that happens ``at_hours`` into a trial.

    * ``remove_robot``: the robot named ``robot``; or, with ``circuit``, a robot serving
      that circuit (paper §5.3: "one of the three robots that were servicing the
      high-value circuit"). The robot is drawn uniformly from those whose greedy policy
      is dedicated to ``circuit`` (every circuit state's greedy choice is ``circuit``);
      if there is none, from those whose last target was on ``circuit`` (the trial log
      says so); if there is none of those either, the next robot to visit a target of
      ``circuit`` breaks down on arrival, so a breakdown experiment never keeps its
      extra robot. The removed robot's learner state is dropped; it leaves any queue.
    * ``add_robot``: a new robot ``name`` (optional) of ``speed`` and ``group`` standing at
      the sink of ``circuit`` (optional, default the first circuit).
    * ``set_value``: ``circuit`` is worth ``value`` for traversals completed from now on.
    """

    at_hours: float
    kind: str
    circuit: str | None = None
    robot: str | None = None
    speed: float | None = None
    value: float | None = None
    name: str | None = None
    group: str | None = None

    def __post_init__(self) -> None:
        _number(self.at_hours, file=None, key="events.at_hours", minimum=0.0, maximum=MAX_HOURS)
        if self.kind not in EVENT_KINDS:
            raise ModelError(
                f"expected one of {', '.join(EVENT_KINDS)}, got {self.kind!r}", key="events.kind"
            )

    @property
    def at_s(self) -> float:
        """Time of the event in seconds from the trial start."""
        return self.at_hours * 3600.0

    def to_mapping(self) -> dict[str, Any]:
        """The ``[[events]]`` table of this event (absent fields omitted)."""
        out: dict[str, Any] = {"at_hours": self.at_hours, "kind": self.kind}
        for name in ("circuit", "robot", "speed", "value", "name", "group"):
            if getattr(self, name) is not None:
                out[name] = getattr(self, name)
        return out


_EVENT_KEYS = {
    "remove_robot": ("at_hours", "kind", "circuit", "robot"),
    "add_robot": ("at_hours", "kind", "speed", "name", "group", "circuit"),
    "set_value": ("at_hours", "kind", "circuit", "value"),
}


@dataclass(frozen=True)
class Scenario:
    """A validated simulation scenario.

    Build one with :func:`load_scenario` or :meth:`Scenario.from_mapping`; do not mutate
    it: :meth:`with_overrides` returns a changed, re-validated copy.

    Examples
    --------
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [3, 1]}],
    ...     "robots": {"count": 2, "speed": 0.25}})
    >>> [r.name for r in sc.robots], sc.circuit_names
    (['r1', 'r2'], ('a',))
    >>> sc.with_overrides({"circuits.a.value": 2.0}).circuits[0].value
    2.0
    """

    name: str
    hours: float
    convergence_hours: float
    seed: int | None
    snapshot_minutes: float
    arena: Arena
    circuits: tuple[Circuit, ...]
    robots: tuple[RobotSpec, ...]
    learner: LearnerSpec
    events: tuple[Event, ...]
    queueing: Mapping[str, Any]
    spatial: Mapping[str, Any]
    description: str = ""
    file: str | None = field(default=None, compare=False)
    source: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    # ----------------------------------------------------------------- derived views

    @property
    def circuit_names(self) -> tuple[str, ...]:
        """Circuit names in index order."""
        return tuple(c.name for c in self.circuits)

    def circuit_index(self, name: str) -> int:
        """Index of the circuit called ``name`` (``ModelError`` if there is none)."""
        for i, c in enumerate(self.circuits):
            if c.name == name:
                return i
        raise ModelError(f"no circuit named {name!r}", file=self.file, key="circuits")

    @functools.cached_property
    def queueing_params(self):  # -> QueueingParams (imported lazily)
        """The validated :class:`~tavc_sched.simulation.theory.queueing_model.QueueingParams`.

        Parsed once: :func:`_build` stores the parameters its validation built, and any
        other scenario parses ``[queueing]`` on first access (the cache lives in the
        instance ``__dict__``, outside the dataclass fields, so equality, hashing and
        :meth:`to_mapping` do not see it).
        """
        from tavc_sched.simulation.theory.queueing_model import QueueingParams

        return QueueingParams.from_mapping(
            self.queueing, file=self.file, key="queueing", circuits=list(self.circuit_names)
        )

    # ----------------------------------------------------------------- construction

    @classmethod
    def from_mapping(
        cls, data: Mapping[str, Any], *, file: str | None = None, base_dir: str | Path | None = None
    ) -> Scenario:
        """Validate a scenario mapping (as read from TOML) and build the scenario.

        ``extends`` is resolved relative to ``base_dir`` (default: the directory of
        ``file``, else the working directory).

        Examples
        --------
        >>> sc = Scenario.from_mapping({
        ...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [3, 1]}],
        ...     "robots": [{"name": "x", "speed": 0.3}]})
        >>> sc.robots[0].speed, sc.learner.alpha
        (0.3, 0.1)
        """
        data = _table(data, file=file, key="")
        if "extends" in data:
            if base_dir is None:
                base_dir = Path(file).parent if file else Path.cwd()
            data = _resolve_extends(data, file=file, base_dir=Path(base_dir), seen=())
        return _build(copy.deepcopy(dict(data)), file=file)

    def to_mapping(self) -> dict[str, Any]:
        """The normalised mapping of this scenario (``from_mapping`` of it is equal).

        Examples
        --------
        >>> sc = Scenario.from_mapping({
        ...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [3, 1]}],
        ...     "robots": {"count": 1, "speed": 0.25}})
        >>> Scenario.from_mapping(sc.to_mapping()) == sc
        True
        """
        out: dict[str, Any] = {
            "scenario": {
                "name": self.name,
                "hours": self.hours,
                "convergence_hours": self.convergence_hours,
                "snapshot_minutes": self.snapshot_minutes,
            },
            "arena": {"width": self.arena.width, "height": self.arena.height},
            "circuits": [
                {"name": c.name, "value": c.value, "source": list(c.source), "sink": list(c.sink)}
                for c in self.circuits
            ],
            "robots": [
                {
                    k: v
                    for k, v in (
                        ("name", r.name),
                        ("speed", r.speed),
                        ("group", r.group),
                        ("start", r.start),
                    )
                    if v is not None
                }
                for r in self.robots
            ],
            "learner": self.learner.to_mapping(self.circuit_names),
            "events": [e.to_mapping() for e in self.events],
            "queueing": copy.deepcopy(dict(self.queueing)),
            "spatial": copy.deepcopy(dict(self.spatial)),
        }
        if self.seed is not None:
            out["scenario"]["seed"] = self.seed
        if self.description:
            out["scenario"]["description"] = self.description
        return out

    def with_overrides(self, overrides: Mapping[str, Any]) -> Scenario:
        """A re-validated copy with dotted keys replaced.

        Keys address the scenario as written (after ``extends``): ``learner.epsilon``,
        ``scenario.hours``, ``queueing.cv``; entries of ``circuits``/``robots`` by name
        (``circuits.high.value``) or index (``circuits[0].value`` or ``circuits.0.value``);
        ``robots.count`` when robots were given as ``[robots] count = ...``.

        Examples
        --------
        >>> sc = Scenario.from_mapping({
        ...     "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [3, 1]}],
        ...     "robots": {"count": 2, "speed": 0.25}})
        >>> len(sc.with_overrides({"robots.count": 4, "learner.epsilon": 0.2}).robots)
        4
        """
        from tavc_sched.simulation._validate import check_mapping

        check_mapping(overrides, "overrides", "{'learner.epsilon': 0.2}")
        data = copy.deepcopy(dict(self.source) if self.source else self.to_mapping())
        for path, value in overrides.items():
            _set_path(data, path, copy.deepcopy(value), file=self.file)
        return _build(data, file=self.file)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file.

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp()
    >>> p = os.path.join(d, "s.toml")
    >>> _ = open(p, "w").write('''
    ... [[circuits]]
    ... name = "a"
    ... value = 1.0
    ... source = [1.0, 1.0]
    ... sink = [3.0, 1.0]
    ... [robots]
    ... count = 3
    ... speed = 0.25
    ... ''')
    >>> len(load_scenario(p).robots)
    3
    """
    path = Path(path)
    data = read_toml(path)
    return Scenario.from_mapping(data, file=str(path), base_dir=path.parent)


# --------------------------------------------------------------------------- extends / overrides


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file; a missing file, a directory, non-UTF-8 bytes or a syntax error is
    a :class:`ModelError` naming the file.

    Shared by the scenario, network and sweep loaders; the rule is the problem loader's
    (:func:`tavc_sched.model.kinds.read_toml`).
    """
    from tavc_sched.model.kinds import read_toml as _read

    return _read(path)


def _deep_merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(dict(base))
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _resolve_extends(
    data: Mapping[str, Any], *, file: str | None, base_dir: Path, seen: tuple[Path, ...]
) -> dict[str, Any]:
    ref = _string(data["extends"], file=file, key="extends")
    base_path = (base_dir / ref).resolve()
    if base_path in seen:
        raise ModelError(f"extends cycle through {base_path}", file=file, key="extends")
    if not base_path.is_file():
        raise ModelError(f"no such file {str(base_path)!r}", file=file, key="extends")
    base = read_toml(base_path)
    if "extends" in base:
        base = _resolve_extends(
            base, file=str(base_path), base_dir=base_path.parent, seen=(*seen, base_path)
        )
    own = {k: v for k, v in data.items() if k != "extends"}
    return _deep_merge(base, own)


def _parse_path(path: str) -> list[str]:
    parts: list[str] = []
    for piece in path.split("."):
        # "circuits[0]" -> "circuits", "0"
        while "[" in piece and piece.endswith("]"):
            head, _, idx = piece.partition("[")
            parts.append(head)
            piece = idx[:-1]
        parts.append(piece)
    if any(not p for p in parts):
        raise ModelError("empty component in override key", key=path)
    return parts


def _set_path(data: dict[str, Any], path: str, value: Any, *, file: str | None) -> None:
    parts = _parse_path(path)
    node: Any = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(node, list):
            index = _find_entry(node, part, path=path, file=file)
            if last:
                node[index] = value
                return
            node = node[index]
        elif isinstance(node, dict):
            if last:
                node[part] = value
                return
            if part not in node:
                node[part] = {}
            node = node[part]
        else:
            raise ModelError("cannot descend into a non-table value", file=file, key=path)


def _find_entry(items: list[Any], part: str, *, path: str, file: str | None) -> int:
    if part.isdigit():
        index = int(part)
        if index >= len(items):
            raise ModelError(f"index {index} out of range (length {len(items)})", file=file, key=path)
        return index
    for i, item in enumerate(items):
        if isinstance(item, Mapping) and item.get("name") == part:
            return i
    raise ModelError(f"no entry named {part!r}", file=file, key=path)


# --------------------------------------------------------------------------- building


def _build(data: dict[str, Any], *, file: str | None) -> Scenario:
    _check_keys(data, _TOP_KEYS, file=file, key="")
    head = _table(data.get("scenario", {}), file=file, key="scenario")
    _check_keys(
        head,
        ("name", "description", "hours", "convergence_hours", "seed", "snapshot_minutes"),
        file=file,
        key="scenario",
    )
    default_name = Path(file).stem if file else "scenario"
    name = _string(head.get("name", default_name), file=file, key="scenario.name")
    description = head.get("description", "")
    if not isinstance(description, str):
        raise ModelError("expected a string", file=file, key="scenario.description")
    hours = _number(head.get("hours", 10.0), file=file, key="scenario.hours", minimum=0.0,
                    strict=True, maximum=MAX_HOURS)
    conv = _number(
        head.get("convergence_hours", 0.0), file=file, key="scenario.convergence_hours", minimum=0.0
    )
    if conv > hours:
        raise ModelError(
            f"expected at most scenario.hours = {hours:g}, got {conv:g}",
            file=file,
            key="scenario.convergence_hours",
        )
    seed = head.get("seed")
    if seed is not None:
        seed = _integer(seed, file=file, key="scenario.seed")
    snap = _number(
        head.get("snapshot_minutes", 30.0), file=file, key="scenario.snapshot_minutes", minimum=0.0
    )
    if snap > 0 and hours * 60.0 / snap > MAX_SNAPSHOTS:
        raise ModelError(
            f"a Q-table snapshot every {snap:g} min of a {hours:g} h trial is "
            f"{hours * 60.0 / snap:.3g} snapshots, expected at most {MAX_SNAPSHOTS:,}",
            file=file, key="scenario.snapshot_minutes")

    arena = _build_arena(data.get("arena", {}), file=file)
    circuits = _build_circuits(data.get("circuits"), file=file, arena=arena)
    names = tuple(c.name for c in circuits)
    robots = _build_robots(data.get("robots"), file=file, circuits=names)
    learner = _build_learner(data.get("learner", {}), file=file, circuits=names)
    if learner.counts is not None and sum(learner.counts) != len(robots):
        # A hand-coded allocation places every robot: with more or fewer the learner
        # would quietly run another one (5 + 5 counts of 6 robots ran as 3:3).
        raise ModelError(
            f"counts place {sum(learner.counts)} robots ("
            + ", ".join(f"{c} = {n}" for c, n in zip(names, learner.counts, strict=True))
            + f"), the scenario has {len(robots)}; expected counts that sum to the robot count",
            file=file, key="learner.counts")
    events = _build_events(data.get("events", []), file=file, circuits=names, robots=robots)
    # The robots alone were checked as they were read: here the ones events add, and
    # the trial length.
    total = len(robots) + sum(e.kind == "add_robot" for e in events)
    check_trial_size(total, hours, file=file,
                     key="events" if total > MAX_ROBOTS else "scenario.hours")

    queueing = dict(_table(data.get("queueing", {}), file=file, key="queueing"))
    spatial = dict(_table(data.get("spatial", {}), file=file, key="spatial"))
    params = _validate_backend_params(queueing, spatial, file=file, circuits=names)

    scenario = Scenario(
        name=name,
        hours=hours,
        convergence_hours=conv,
        seed=seed,
        snapshot_minutes=snap,
        arena=arena,
        circuits=circuits,
        robots=robots,
        learner=learner,
        events=events,
        queueing=queueing,
        spatial=spatial,
        description=description,
        file=file,
        source=data,
    )
    if params is not None:
        # Prime the cached_property with the parameters validation just built.
        scenario.__dict__["queueing_params"] = params
    return scenario


def _build_arena(raw: Any, *, file: str | None) -> Arena:
    raw = _table(raw, file=file, key="arena")
    _check_keys(raw, ("width", "height"), file=file, key="arena")
    width = _number(raw.get("width", 12.0), file=file, key="arena.width", minimum=0.0, strict=True,
                    maximum=MAX_ARENA_M)
    height = _number(raw.get("height", 8.0), file=file, key="arena.height", minimum=0.0,
                     strict=True, maximum=MAX_ARENA_M)
    return Arena(width, height)


def _build_circuits(raw: Any, *, file: str | None, arena: Arena) -> tuple[Circuit, ...]:
    if raw is None:
        raise ModelError("missing; expected at least one [[circuits]] table", file=file, key="circuits")
    if not isinstance(raw, list) or not raw:
        raise ModelError("expected a non-empty array of tables", file=file, key="circuits")
    out: list[Circuit] = []
    for i, entry in enumerate(raw):
        key = f"circuits[{i}]"
        entry = _table(entry, file=file, key=key)
        _check_keys(entry, ("name", "value", "source", "sink"), file=file, key=key)
        for req in ("name", "value", "source", "sink"):
            if req not in entry:
                raise ModelError("missing required key", file=file, key=f"{key}.{req}")
        name = _string(entry["name"], file=file, key=f"{key}.name")
        if any(c.name == name for c in out):
            raise ModelError(f"duplicate circuit name {name!r}", file=file, key=f"{key}.name")
        out.append(
            Circuit(
                name=name,
                value=_number(entry["value"], file=file, key=f"{key}.value", minimum=0.0,
                              maximum=MAX_VALUE),
                source=_point(entry["source"], file=file, key=f"{key}.source", arena=arena),
                sink=_point(entry["sink"], file=file, key=f"{key}.sink", arena=arena),
            )
        )
    return tuple(out)


def _optional_group(value: Any, *, file: str | None, key: str) -> str | None:
    return None if value is None else _string(value, file=file, key=key)


def _optional_circuit(value: Any, *, file: str | None, key: str, circuits: Sequence[str]) -> str | None:
    if value is None:
        return None
    name = _string(value, file=file, key=key)
    if name not in circuits:
        raise ModelError(
            f"no circuit named {name!r}; expected one of {', '.join(circuits)}", file=file, key=key
        )
    return name


def _build_robots(raw: Any, *, file: str | None, circuits: Sequence[str]) -> tuple[RobotSpec, ...]:
    if raw is None:
        raise ModelError("missing; expected [[robots]] tables or [robots] count", file=file, key="robots")
    if isinstance(raw, Mapping):
        _check_keys(raw, ("count", "speed", "group", "start"), file=file, key="robots")
        for req in ("count", "speed"):
            if req not in raw:
                raise ModelError("missing required key", file=file, key=f"robots.{req}")
        count = _integer(raw["count"], file=file, key="robots.count")
        if count < 1:
            raise ModelError(f"expected at least one robot, got {count}", file=file,
                             key="robots.count")
        check_trial_size(count, 0.0, file=file, key="robots.count")  # before building them
        speed = _speed(raw["speed"], file=file, key="robots.speed")
        group = _optional_group(raw.get("group"), file=file, key="robots.group")
        start = _optional_circuit(raw.get("start"), file=file, key="robots.start", circuits=circuits)
        # Without an explicit start the robots are dealt round-robin over the circuits'
        # sinks, so no circuit is favoured by where the robots happen to stand.
        return tuple(
            RobotSpec(f"r{i + 1}", speed, group, start or circuits[i % len(circuits)])
            for i in range(count)
        )
    if not isinstance(raw, list):
        raise ModelError("expected an array of tables or a table", file=file, key="robots")
    check_trial_size(len(raw), 0.0, file=file, key="robots")
    out: list[RobotSpec] = []
    for i, entry in enumerate(raw):
        key = f"robots[{i}]"
        entry = _table(entry, file=file, key=key)
        _check_keys(entry, ("name", "speed", "group", "start"), file=file, key=key)
        if "speed" not in entry:
            raise ModelError("missing required key", file=file, key=f"{key}.speed")
        name = _string(entry.get("name", f"r{i + 1}"), file=file, key=f"{key}.name")
        if any(r.name == name for r in out):
            raise ModelError(f"duplicate robot name {name!r}", file=file, key=f"{key}.name")
        start = _optional_circuit(entry.get("start"), file=file, key=f"{key}.start", circuits=circuits)
        out.append(
            RobotSpec(
                name=name,
                speed=_speed(entry["speed"], file=file, key=f"{key}.speed"),
                group=_optional_group(entry.get("group"), file=file, key=f"{key}.group"),
                start=start or circuits[i % len(circuits)],
            )
        )
    return tuple(out)


_LEARNER_KEYS = (
    "kind",
    "selection",
    "epsilon",
    "exploration",
    "tau",
    "alpha",
    "gamma",
    "q_init",
    "reward_scale",
    "counts",
    "params",
)


def _build_learner(raw: Any, *, file: str | None, circuits: Sequence[str]) -> LearnerSpec:
    raw = _table(raw, file=file, key="learner")
    _check_keys(raw, _LEARNER_KEYS, file=file, key="learner")
    d = LearnerSpec()
    kind = _string(raw.get("kind", d.kind), file=file, key="learner.kind")
    if kind not in learner_kinds():
        raise ModelError(
            f"unknown learner {kind!r}; expected one of {', '.join(learner_kinds())}",
            file=file,
            key="learner.kind",
        )
    selection = raw.get("selection", d.selection)
    if selection not in ("epsilon", "softmax"):
        raise ModelError(
            f"expected 'epsilon' or 'softmax', got {selection!r}", file=file, key="learner.selection"
        )
    exploration = raw.get("exploration", d.exploration)
    if exploration not in EXPLORATIONS:
        raise ModelError(f"expected one of {', '.join(EXPLORATIONS)}, got {exploration!r}",
                         file=file, key="learner.exploration")
    q_init = raw.get("q_init", list(d.q_init))
    if not isinstance(q_init, list | tuple) or len(q_init) != 2:
        raise ModelError(f"expected [low, high], got {q_init!r}", file=file, key="learner.q_init")
    lo = _number(q_init[0], file=file, key="learner.q_init[0]")
    hi = _number(q_init[1], file=file, key="learner.q_init[1]")
    if lo > hi:
        raise ModelError("expected [low, high] with low <= high", file=file, key="learner.q_init")
    counts = None
    if "counts" in raw:
        if kind != "fixed":
            raise ModelError("only meaningful with kind = 'fixed'", file=file, key="learner.counts")
        counts = _build_counts(raw["counts"], file=file, circuits=circuits)
    elif kind == "fixed":
        raise ModelError(
            "kind = 'fixed' needs counts, e.g. counts = {high = 3, low = 3}",
            file=file,
            key="learner.counts",
        )
    params = dict(_table(raw.get("params", {}), file=file, key="learner.params"))

    def num(name: str, **bounds: Any) -> float:
        return _number(raw.get(name, getattr(d, name)), file=file, key=f"learner.{name}", **bounds)

    spec = LearnerSpec(
        kind=kind,
        selection=selection,
        epsilon=num("epsilon", minimum=0.0, maximum=1.0),
        exploration=exploration,
        tau=num("tau", minimum=0.0, strict=True),
        alpha=num("alpha", minimum=0.0, maximum=1.0),
        gamma=num("gamma", minimum=0.0, maximum=1.0),
        q_init=(lo, hi),
        reward_scale=num("reward_scale", minimum=0.0, strict=True),
        counts=counts,
        params=params,
    )
    validate_params(spec, file=file)
    return spec


def _build_counts(raw: Any, *, file: str | None, circuits: Sequence[str]) -> tuple[int, ...]:
    key = "learner.counts"
    if isinstance(raw, Mapping):
        for name in raw:
            if name not in circuits:
                raise ModelError(
                    f"no circuit named {name!r}; expected one of {', '.join(circuits)}",
                    file=file,
                    key=f"{key}.{name}",
                )
        return tuple(
            _integer(raw.get(c, 0), file=file, key=f"{key}.{c}") for c in circuits
        )
    if isinstance(raw, list):
        if len(raw) != len(circuits):
            raise ModelError(
                f"expected {len(circuits)} counts (one per circuit), got {len(raw)}", file=file, key=key
            )
        return tuple(_integer(v, file=file, key=f"{key}[{i}]") for i, v in enumerate(raw))
    raise ModelError("expected a table {circuit = count} or an array", file=file, key=key)


def _build_events(
    raw: Any, *, file: str | None, circuits: Sequence[str], robots: Sequence[RobotSpec]
) -> tuple[Event, ...]:
    if not isinstance(raw, list):
        raise ModelError("expected an array of tables", file=file, key="events")
    known_robots = {r.name for r in robots}
    out: list[Event] = []
    for i, entry in enumerate(raw):
        key = f"events[{i}]"
        entry = _table(entry, file=file, key=key)
        kind = entry.get("kind")
        if kind not in EVENT_KINDS:
            raise ModelError(
                f"expected one of {', '.join(EVENT_KINDS)}, got {kind!r}", file=file, key=f"{key}.kind"
            )
        _check_keys(entry, _EVENT_KEYS[kind], file=file, key=key)
        if "at_hours" not in entry:
            raise ModelError("missing required key", file=file, key=f"{key}.at_hours")
        at = _number(entry["at_hours"], file=file, key=f"{key}.at_hours", minimum=0.0,
                     maximum=MAX_HOURS)
        circuit = _optional_circuit(
            entry.get("circuit"), file=file, key=f"{key}.circuit", circuits=circuits
        )
        fields: dict[str, Any] = {"at_hours": at, "kind": kind, "circuit": circuit}
        if kind == "remove_robot":
            robot = entry.get("robot")
            if (robot is None) == (circuit is None):
                raise ModelError("expected exactly one of 'robot' or 'circuit'", file=file, key=key)
            if robot is not None:
                robot = _string(robot, file=file, key=f"{key}.robot")
                if robot not in known_robots:
                    raise ModelError(
                        f"no robot named {robot!r} (robots and earlier add_robot events)",
                        file=file,
                        key=f"{key}.robot",
                    )
            fields["robot"] = robot
        elif kind == "add_robot":
            if "speed" not in entry:
                raise ModelError("missing required key", file=file, key=f"{key}.speed")
            fields["speed"] = _speed(entry["speed"], file=file, key=f"{key}.speed")
            fields["group"] = _optional_group(entry.get("group"), file=file, key=f"{key}.group")
            if "name" in entry:
                new = _string(entry["name"], file=file, key=f"{key}.name")
                if new in known_robots:
                    raise ModelError(f"duplicate robot name {new!r}", file=file, key=f"{key}.name")
                known_robots.add(new)
                fields["name"] = new
        else:  # set_value
            if circuit is None or "value" not in entry:
                raise ModelError("set_value needs 'circuit' and 'value'", file=file, key=key)
            fields["value"] = _number(entry["value"], file=file, key=f"{key}.value", minimum=0.0,
                                      maximum=MAX_VALUE)
        out.append(Event(**fields))
    # Stable by time, so simultaneous events keep file order.
    return tuple(sorted(out, key=lambda e: e.at_hours))


def _validate_backend_params(
    queueing: Mapping[str, Any], spatial: Mapping[str, Any], *, file: str | None, circuits: Sequence[str]
) -> Any:
    """Validate ``[queueing]`` and ``[spatial]`` with their owners' parsers, when present.

    Returns the parsed ``QueueingParams`` (``None`` if the queueing model is absent).
    """
    params = None
    try:
        qm = importlib.import_module("tavc_sched.simulation.theory.queueing_model")
    except ModuleNotFoundError as exc:
        if exc.name != "tavc_sched.simulation.theory.queueing_model":
            raise
    else:
        params = qm.QueueingParams.from_mapping(queueing, file=file, key="queueing",
                                                circuits=list(circuits))
    if not spatial:
        return params
    try:
        sp = importlib.import_module("tavc_sched.simulation.backends.spatial.params")
    except ModuleNotFoundError as exc:
        if exc.name != "tavc_sched.simulation.backends.spatial.params":
            raise
    else:
        sp.SpatialParams.from_mapping(spatial, file=file, key="spatial")
    return params
