"""Reading and writing problem model files (TOML); the format is in ``docs/model-format.md``.

Every error names the file, the key (a dotted path) and what was expected.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from tavc_sched._errors import ModelError
from tavc_sched.model._limits import check_magnitude
from tavc_sched.model.interaction import (
    AllocationTable,
    Composition,
    CountBased,
    Identical,
    Interaction,
    MachineCount,
    SubsetComponent,
    Uniform,
    Unrelated,
)
from tavc_sched.model.problem import Job, Machine, Problem, TaskClass

_TOP = {"problem", "machines", "classes", "jobs", "interaction"}
_INTERACTION_KEYS = {
    "identical": {"kind", "allow_idle"},
    "uniform": {"kind", "allow_idle"},
    "unrelated": {"kind", "allow_idle", "times", "speeds"},
    "count": {"kind", "allow_idle", "times", "frequencies"},
    "machine_count": {"kind", "allow_idle", "times"},
    "table": {"kind", "allow_idle", "entries"},
    "composition": {"kind", "allow_idle", "classes"},
}


def _keys(table: Mapping, allowed: set[str], key: str) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        where = f"{key}." if key else ""
        raise ModelError(
            f"unknown key {unknown[0]!r}; expected one of {', '.join(sorted(allowed))}",
            key=f"{where}{unknown[0]}",
        )


def _table(value: Any, key: str) -> Mapping:
    if not isinstance(value, Mapping):
        raise ModelError(f"expected a table, got {type(value).__name__}", key=key)
    return value


def _array_of_tables(value: Any, key: str) -> list[Mapping]:
    if not isinstance(value, list) or not all(isinstance(v, Mapping) for v in value):
        raise ModelError(f"expected an array of tables ([[{key}]]), got {type(value).__name__}", key=key)
    return value


def _number_list(value: Any, key: str) -> list[float]:
    if not isinstance(value, list):
        raise ModelError(f"expected a list of numbers, got {type(value).__name__}", key=key)
    for idx, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ModelError(f"expected a number, got {v!r}", key=f"{key}[{idx}]")
    return [float(v) for v in value]


def _str(value: Any, key: str) -> str:
    if not isinstance(value, str):
        raise ModelError(f"expected a string, got {value!r}", key=key)
    return value


def _resolve(names: Mapping[str, int], name: Any, key: str, what: str) -> int | None:
    if isinstance(name, str) and name.lower() == "idle":
        return None
    if not isinstance(name, str) or name not in names:
        raise ModelError(f"unknown {what} {name!r}; known: {', '.join(names)}", key=key)
    return names[name]


def _build(fn, key: str, **kwargs):
    """Construct a dataclass, prefixing the key of a ModelError it raises."""
    try:
        return fn(**kwargs)
    except ModelError as exc:
        inner = f"{key}.{exc.key}" if exc.key else key
        raise ModelError(exc.reason, key=inner) from None


def _machines(data: Mapping) -> tuple[Machine, ...]:
    out = []
    for idx, row in enumerate(_array_of_tables(data.get("machines", []), "machines")):
        key = f"machines[{idx}]"
        _keys(row, {"name", "speed"}, key)
        if "name" not in row:
            raise ModelError("missing key 'name'", key=key)
        out.append(_build(Machine, key, name=row["name"], speed=row.get("speed", 1.0)))
    if not out:
        raise ModelError("expected at least one [[machines]] entry", key="machines")
    return tuple(out)


def _classes(data: Mapping) -> tuple[TaskClass, ...]:
    rows = _array_of_tables(data.get("classes", [{"name": "default"}]), "classes")
    out = []
    for idx, row in enumerate(rows):
        key = f"classes[{idx}]"
        _keys(row, {"name", "value"}, key)
        if "name" not in row:
            raise ModelError("missing key 'name'", key=key)
        value = row.get("value", 1.0)
        if isinstance(value, bool):
            raise ModelError(f"expected a number, got {value!r}", key=f"{key}.value")
        out.append(_build(TaskClass, key, name=row["name"], value=value))
    return tuple(out)


def _jobs(data: Mapping, class_index: Mapping[str, int]) -> tuple[Job, ...]:
    out = []
    for idx, row in enumerate(_array_of_tables(data.get("jobs", []), "jobs")):
        key = f"jobs[{idx}]"
        _keys(row, {"name", "weight", "class", "work"}, key)
        if "name" not in row:
            raise ModelError("missing key 'name'", key=key)
        if "class" in row:
            cls = _resolve(class_index, row["class"], f"{key}.class", "class")
            if cls is None:
                raise ModelError("a job cannot be of class 'idle'", key=f"{key}.class")
        elif len(class_index) == 1:
            cls = 0
        else:
            raise ModelError("missing key 'class' (the problem has several classes)", key=key)
        for field_name in ("weight", "work"):
            if isinstance(row.get(field_name), bool):
                raise ModelError(f"expected a number, got {row[field_name]!r}", key=f"{key}.{field_name}")
        out.append(
            _build(Job, key, name=row["name"], weight=row.get("weight", 1.0), cls=cls, work=row.get("work", 1.0))
        )
    return tuple(out)


def _per_name(table: Any, names: Mapping[str, int], key: str, what: str) -> Mapping[int, Any]:
    table = _table(table, key)
    out: dict[int, Any] = {}
    for name, value in table.items():
        idx = _resolve(names, name, f"{key}.{name}", what)
        if idx is None:
            raise ModelError(f"expected a {what} name, got 'idle'", key=f"{key}.{name}")
        out[idx] = value
    missing = [n for n, i in names.items() if i not in out]
    if missing:
        raise ModelError(f"missing {what} {missing[0]!r} (expected one entry per {what})", key=key)
    return out


def _times_from(source: str, raw: Any, key: str, m: int) -> list[float]:
    """Per-unit times for n = 1..m from a list of times or of completion frequencies."""
    values = _number_list(raw, key)
    if len(values) != m:
        raise ModelError(f"expected {m} entries (n = 1..{m}), got {len(values)}", key=key)
    if source == "times":
        return values
    times = []
    for n, c in enumerate(values, start=1):
        if not np.isfinite(c) or c <= 0:
            raise ModelError(f"expected a positive frequency, got {c}", key=f"{key}[{n - 1}]")
        check_magnitude(c, f"{key}[{n - 1}]", "frequency")
        # The time n / c is what the model uses: name the frequency it came from.
        check_magnitude(n / c, f"{key}[{n - 1}]", f"frequency whose time {n}/c")
        times.append(n / c)
    return times


def _count_source(spec: Mapping, key: str) -> str:
    """Which of 'times' or 'frequencies' a count-based table gives (exactly one)."""
    if "times" in spec and "frequencies" in spec:
        raise ModelError("give either 'times' or 'frequencies', not both", key=key)
    source = "frequencies" if "frequencies" in spec else "times"
    if source not in spec:
        raise ModelError("missing key 'times' (or 'frequencies')", key=key)
    return source


def _count_times(spec: Mapping, key: str, m: int) -> list[float]:
    source = _count_source(spec, key)
    return _times_from(source, spec[source], f"{key}.{source}", m)


def _machine_rows(table: Any, key: str, machines, m_index: Mapping[str, int]) -> np.ndarray:
    """An (m, m) block of per-unit times: for every machine a row for n = 1..m."""
    m = len(machines)
    block = np.empty((m, m))
    for j, row in _per_name(table, m_index, key, "machine").items():
        block[j] = _times_from("times", row, f"{key}.{machines[j].name}", m)
    return block


def _interaction(spec: Mapping, machines, classes, jobs) -> Interaction:
    kind = _str(spec.get("kind", "identical"), "interaction.kind")
    if kind not in _INTERACTION_KEYS:
        raise ModelError(
            f"unknown kind {kind!r}; expected one of {', '.join(_INTERACTION_KEYS)}", key="interaction.kind"
        )
    _keys(spec, _INTERACTION_KEYS[kind], "interaction")
    m_index = {mc.name: j for j, mc in enumerate(machines)}
    c_index = {c.name: k for k, c in enumerate(classes)}
    j_index = {job.name: i for i, job in enumerate(jobs)}
    m = len(machines)
    if kind == "identical":
        return Identical()
    if kind == "uniform":
        return Uniform()
    if kind == "unrelated":
        if ("times" in spec) == ("speeds" in spec):
            raise ModelError("give exactly one of 'times' (p_ij) or 'speeds' (s_ij)", key="interaction")
        field_name = "times" if "times" in spec else "speeds"
        rows = _per_name(spec[field_name], j_index, f"interaction.{field_name}", "job")
        table = np.empty((len(jobs), m))
        for i, row in rows.items():
            vals = _number_list(row, f"interaction.{field_name}.{jobs[i].name}")
            if len(vals) != m:
                raise ModelError(f"expected {m} entries (one per machine), got {len(vals)}", key=f"interaction.{field_name}.{jobs[i].name}")
            table[i] = vals
        if field_name == "speeds":
            if np.any(table <= 0) or not np.all(np.isfinite(table)):
                raise ModelError("expected positive finite speeds", key="interaction.speeds")
            work = np.array([[jobs[i].work for _ in range(m)] for i in range(len(jobs))])
            for (i, j), v in np.ndenumerate(table):
                key = f"interaction.speeds.{jobs[i].name}[{j}]"
                check_magnitude(float(v), key, "speed")
                # p_ij = work / s_ij is what the model uses: name the speed it came from.
                check_magnitude(float(work[i, j] / v), key, "speed whose time work/speed")
            table = work / table
        return Unrelated(table)
    if kind == "count":
        source = _count_source(spec, "interaction")
        rows = _per_name(spec[source], c_index, f"interaction.{source}", "class")
        times = np.empty((len(classes), m))
        for k, row in rows.items():
            times[k] = _times_from(source, row, f"interaction.{source}.{classes[k].name}", m)
        return CountBased(times)
    if kind == "machine_count":
        if "times" not in spec:
            raise ModelError("missing key 'times'", key="interaction")
        per_class = _per_name(spec["times"], c_index, "interaction.times", "class")
        times = np.empty((len(classes), m, m))
        for k, block in per_class.items():
            times[k] = _machine_rows(block, f"interaction.times.{classes[k].name}", machines, m_index)
        return MachineCount(times)
    if kind == "table":
        entries: dict[tuple, tuple[float, ...]] = {}
        for idx, row in enumerate(_array_of_tables(spec.get("entries", []), "interaction.entries")):
            key = f"interaction.entries[{idx}]"
            _keys(row, {"allocation", "times"}, key)
            for need in ("allocation", "times"):
                if need not in row:
                    raise ModelError(f"missing key {need!r}", key=key)
            if not isinstance(row["allocation"], list) or len(row["allocation"]) != m:
                raise ModelError(f"expected a list of {m} class names (or 'idle'), one per machine", key=f"{key}.allocation")
            alloc = tuple(_resolve(c_index, v, f"{key}.allocation[{j}]", "class") for j, v in enumerate(row["allocation"]))
            if alloc in entries:
                raise ModelError("duplicate allocation", key=f"{key}.allocation")
            entries[alloc] = tuple(_number_list(row["times"], f"{key}.times"))
        return AllocationTable(entries)
    # composition
    per_class = _per_name(spec.get("classes", {}), c_index, "interaction.classes", "class")
    components: list[tuple[str, object]] = []
    for k in range(len(classes)):
        key = f"interaction.classes.{classes[k].name}"
        comp = _table(per_class[k], key)
        ckind = _str(comp.get("kind", "count"), f"{key}.kind")
        if ckind == "count":
            _keys(comp, {"kind", "times", "frequencies"}, key)
            components.append(("count", tuple(_count_times(comp, key, m))))
        elif ckind == "machine_count":
            _keys(comp, {"kind", "times"}, key)
            block = _machine_rows(comp.get("times", {}), f"{key}.times", machines, m_index)
            components.append(("machine_count", block))
        elif ckind == "subset":
            _keys(comp, {"kind", "entries"}, key)
            table: dict[frozenset[int], dict[int, float]] = {}
            for idx, row in enumerate(_array_of_tables(comp.get("entries", []), f"{key}.entries")):
                rkey = f"{key}.entries[{idx}]"
                _keys(row, {"machines", "times"}, rkey)
                names = row.get("machines")
                if not isinstance(names, list) or not names:
                    raise ModelError("expected a non-empty list of machine names", key=f"{rkey}.machines")
                js = [_resolve(m_index, v, f"{rkey}.machines[{q}]", "machine") for q, v in enumerate(names)]
                if None in js or len(set(js)) != len(js):
                    raise ModelError("expected distinct machine names", key=f"{rkey}.machines")
                vals = _number_list(row.get("times"), f"{rkey}.times")
                if len(vals) != len(js):
                    raise ModelError(f"expected {len(js)} times (one per listed machine), got {len(vals)}", key=f"{rkey}.times")
                s = frozenset(js)
                if s in table:
                    raise ModelError("duplicate machine set", key=f"{rkey}.machines")
                table[s] = dict(zip(js, vals, strict=True))
            components.append(("subset", SubsetComponent(table)))
        else:
            raise ModelError(f"expected kind count, machine_count or subset, got {ckind!r}", key=f"{key}.kind")
    return Composition(tuple(components))


def _check_speeds_used(data: Mapping, kind: str) -> None:
    """Refuse a machine speed that the interaction kind would ignore without a word.

    Only uniform machines (``p_i / s_j``) use ``speed``; a speed of 1 (what
    :func:`dump_problem` writes for every machine) changes nothing and is accepted.
    """
    if kind == "uniform":
        return
    for i, row in enumerate(data.get("machines", [])):
        if isinstance(row, Mapping) and "speed" in row and row["speed"] != 1:
            raise ModelError(f"machine speeds are used only by kind = 'uniform'; kind {kind!r} "
                             "would ignore this one (drop it, or use kind = 'uniform')",
                             key=f"machines[{i}].speed")


def problem_from_mapping(data: Mapping, *, file: str | None = None) -> Problem:
    """Build and validate a :class:`Problem` from parsed TOML data.

    Examples
    --------
    >>> p = problem_from_mapping({"machines": [{"name": "m1"}], "jobs": [{"name": "J", "work": 2}]})
    >>> p.time(0, 0, (0,))
    2.0
    >>> problem_from_mapping({"machines": [{"name": "m1", "speed": -1}]})
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: machines[0].speed: expected a positive finite number, got -1
    """
    try:
        data = _table(data, "")
        _keys(data, _TOP, "")
        meta = _table(data.get("problem", {}), "problem")
        _keys(meta, {"name", "description"}, "problem")
        machines = _machines(data)
        classes = _classes(data)
        c_index = {c.name: k for k, c in enumerate(classes)}
        jobs = _jobs(data, c_index)
        spec = _table(data.get("interaction", {"kind": "identical"}), "interaction")
        allow_idle = spec.get("allow_idle", False)
        if not isinstance(allow_idle, bool):
            raise ModelError(f"expected true or false, got {allow_idle!r}", key="interaction.allow_idle")
        interaction = _interaction(spec, machines, classes, jobs)
        _check_speeds_used(data, interaction.kind)
        return Problem(
            machines=machines,
            classes=classes,
            jobs=jobs,
            interaction=interaction,
            allow_idle=allow_idle,
            name=_str(meta.get("name", Path(file).stem if file else "problem"), "problem.name"),
            description=_str(meta.get("description", ""), "problem.description"),
        )
    except ModelError as exc:
        if file is None or exc.file is not None:
            raise
        raise ModelError(exc.reason, file=file, key=exc.key) from None


def load_problem(path: str | Path) -> Problem:
    """Read and validate a problem model file (TOML, or a UPMSP-TWCT ``.xlsx`` instance).

    Examples
    --------
    >>> import tavc_sched.model as tm
    >>> p = tm.load_problem(tm.model_path("paper/table5.toml"))
    >>> p.interaction.kind, p.m, p.K
    ('table', 2, 2)
    """
    from tavc_sched.model.kinds import read_toml

    path = Path(path)
    if path.suffix.lower() == ".xlsx":  # a UPMSP-TWCT benchmark instance (model.upmsp)
        from tavc_sched.model.upmsp import instance_mapping

        return problem_from_mapping(instance_mapping(path), file=str(path))
    return problem_from_mapping(read_toml(path), file=str(path))


def problem_to_mapping(problem: Problem) -> dict:
    """The TOML-ready mapping of a problem (the inverse of :func:`problem_from_mapping`)."""
    out: dict[str, Any] = {"problem": {"name": problem.name}}
    if problem.description:
        out["problem"]["description"] = problem.description
    out["machines"] = [{"name": m.name, "speed": m.speed} for m in problem.machines]
    out["classes"] = [{"name": c.name, "value": c.value} for c in problem.classes]
    if problem.jobs:
        out["jobs"] = [
            {"name": j.name, "weight": j.weight, "class": problem.classes[j.cls].name, "work": j.work}
            for j in problem.jobs
        ]
    inter = problem.interaction.to_mapping(problem)
    if problem.allow_idle:
        inter["allow_idle"] = True
    out["interaction"] = inter
    return out


def dump_problem(problem: Problem, path: str | Path | None = None) -> str:
    """Write a problem as TOML (to ``path`` if given) and return the text."""
    text = tomli_w.dumps(problem_to_mapping(problem))
    if path is not None:
        from tavc_sched._io import write_text

        write_text(path, text)
    return text


def as_problem(problem: Any, name: str = "problem", *, duck: tuple[str, ...] = ()) -> Any:
    """A :class:`~tavc_sched.model.Problem`: given one, or loaded from a model file path.

    ``duck`` names attributes that make any other object acceptable too (``evaluate``
    documents that it takes anything with ``m``, ``n``, ``jobs``, ``machines``, ``time``).

    Examples
    --------
    >>> from tavc_sched.model import model_path
    >>> as_problem(str(model_path("paper/table5.toml"))).name
    'table5'
    >>> as_problem(42)
    Traceback (most recent call last):
    ...
    TypeError: problem must be a Problem or the path of a model file, got int 42; load one with tavc_sched.model.load_problem(path)
    """
    if isinstance(problem, Problem):
        return problem
    if isinstance(problem, str | os.PathLike):
        return load_problem(problem)
    if duck and all(hasattr(problem, a) for a in duck):
        return problem
    raise TypeError(f"{name} must be a Problem or the path of a model file, got "
                    f"{type(problem).__name__} {problem!r}; load one with "
                    "tavc_sched.model.load_problem(path)")
