"""Interaction functions ``g(A)``: how a job's processing time depends on the allocation.

Every kind answers two questions (DESIGN.md, rate reading):

* :meth:`Interaction.job_time` -- the time job ``i`` would take on machine ``j`` if the
  job-allocation ``alloc`` (entry per machine: a job index or ``None``) held throughout;
  while it holds, the job progresses at rate ``1 / job_time``.
* :meth:`Interaction.class_time` -- the same for a unit-work job of class ``k`` under a
  class-allocation (entry per machine: a class index or ``None``). Games use this.

Classical kinds (identical, uniform, unrelated) ignore the allocation. The spatially
classifiable (sc) kinds look only at the machines working on the job's own class:
``count`` (homogeneous sc, paper Eq. 7: only their number), ``machine_count``
(heterogeneous sc: their number, with a time per machine) and ``composition`` (one
independent component per class). ``table`` gives a time per machine for every class
allocation (paper Tables 5 and 6) and may couple classes. ``function`` wraps a Python
callable; it is for code (for example Theorem 1's reduction), never read from files.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from tavc_sched._errors import ModelError, TavcError
from tavc_sched.model._limits import check_magnitude

if TYPE_CHECKING:  # pragma: no cover
    from tavc_sched.model.problem import Problem

Allocation = tuple[int | None, ...]


def class_allocation(problem: Problem, alloc: Allocation) -> Allocation:
    """Turn a job-allocation into the class-allocation it induces.

    Examples
    --------
    >>> from tavc_sched.model import Problem, Machine, TaskClass, Job
    >>> p = Problem(machines=(Machine("m1"), Machine("m2")),
    ...             classes=(TaskClass("a"), TaskClass("b")),
    ...             jobs=(Job("J1", cls=1), Job("J2", cls=0)))
    >>> class_allocation(p, (0, None))
    (1, None)
    """
    return tuple(None if i is None else problem.jobs[i].cls for i in alloc)


def class_counts(class_alloc: Allocation, n_classes: int) -> np.ndarray:
    """Number of machines on each class.

    Examples
    --------
    >>> class_counts((0, 1, 1, None), 2).tolist()
    [1, 2]
    """
    counts = np.zeros(n_classes, dtype=int)
    for k in class_alloc:
        if k is not None:
            counts[k] += 1
    return counts


def completion_frequencies(times: np.ndarray) -> np.ndarray:
    """Completion frequencies ``c[k, n] = n / t[k, n-1]`` with a leading ``c[k, 0] = 0`` column.

    ``times[k, n-1]`` is a class-k unit's time with ``n`` machines on class k.

    Examples
    --------
    >>> completion_frequencies(np.array([[2.0, 4.0]])).tolist()
    [[0.0, 0.5, 0.5]]
    """
    t = np.asarray(times, dtype=float)
    n = np.arange(1, t.shape[1] + 1)
    return np.hstack([np.zeros((t.shape[0], 1)), n / t])


def _check_time(value: float, key: str, *, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"expected a number, got {value!r}", key=key) from None
    if math.isnan(v) or math.isinf(v):
        raise ModelError(f"expected a finite time, got {v}", key=key)
    if v < 0 or (v == 0 and not allow_zero):
        raise ModelError(f"expected a positive time, got {v}", key=key)
    return check_magnitude(v, key, "time")


def _time_array(values: Sequence, key: str, length: int) -> np.ndarray:
    if isinstance(values, str | bytes) or not isinstance(values, Sequence | np.ndarray):
        raise ModelError(f"expected a list of {length} times, got {values!r}", key=key)
    if len(values) != length:
        raise ModelError(f"expected {length} entries (one per n = 1..{length}), got {len(values)}", key=key)
    return np.array([_check_time(v, f"{key}[{n}]") for n, v in enumerate(values)], dtype=float)


class Interaction:
    """Base class of the interaction kinds."""

    kind: ClassVar[str] = ""
    #: ``True`` when the time depends on the allocation (the subscript ID).
    depends_on_allocation: ClassVar[bool] = True
    #: ``True`` when a class-k job's time depends only on the machines on class k.
    spatially_classifiable: ClassVar[bool] = True

    def validate(self, problem: Problem) -> None:
        """Check the interaction against the problem's machines, classes and jobs."""

    def class_time(self, problem: Problem, k: int, j: int, class_alloc: Allocation) -> float:
        raise NotImplementedError

    def job_time(self, problem: Problem, i: int, j: int, alloc: Allocation) -> float:
        job = problem.jobs[i]
        return job.work * self.class_time(problem, job.cls, j, class_allocation(problem, alloc))

    def to_mapping(self, problem: Problem) -> dict:
        """The ``[interaction]`` table that :func:`~tavc_sched.model.io.load_problem` reads back."""
        return {"kind": self.kind}


# ---------------------------------------------------------------- classical kinds


@dataclass(frozen=True)
class Identical(Interaction):
    """Identical machines ``P``: ``g_ij = p_i`` (the job's work)."""

    kind: ClassVar[str] = "identical"
    depends_on_allocation: ClassVar[bool] = False

    def job_time(self, problem: Problem, i: int, j: int, alloc: Allocation) -> float:
        return problem.jobs[i].work

    def class_time(self, problem: Problem, k: int, j: int, class_alloc: Allocation) -> float:
        works = [job.work for job in problem.jobs if job.cls == k]
        if not works:
            # A made-up time would give a game on nothing the file says (it used to be 1).
            raise ModelError(
                f"class {problem.classes[k].name!r} has no jobs to take a time from "
                f"({self.kind} times are the jobs' work; give the class a job or use a "
                "class-based kind)", key=f"classes[{k}]")
        return float(np.mean(works))


@dataclass(frozen=True)
class Uniform(Interaction):
    """Uniform machines ``Q``: ``g_ij = p_i / s_j`` with the machines' speeds."""

    kind: ClassVar[str] = "uniform"
    depends_on_allocation: ClassVar[bool] = False

    def job_time(self, problem: Problem, i: int, j: int, alloc: Allocation) -> float:
        return problem.jobs[i].work / problem.machines[j].speed

    def class_time(self, problem: Problem, k: int, j: int, class_alloc: Allocation) -> float:
        return Identical().class_time(problem, k, j, class_alloc) / problem.machines[j].speed


def _float_array(value: object, key: str) -> np.ndarray:
    """A table of times given as nested lists or an array, as a float array (Python users
    write lists; the lookups index it as an array)."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"expected a table of numbers, got {value!r}", key=key) from None


@dataclass(frozen=True)
class Unrelated(Interaction):
    """Unrelated machines ``R``: an explicit ``p_ij`` table (jobs x machines)."""

    times: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    kind: ClassVar[str] = "unrelated"
    depends_on_allocation: ClassVar[bool] = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "times", _float_array(self.times, "interaction.times"))

    def validate(self, problem: Problem) -> None:
        t = np.asarray(self.times, dtype=float)
        if t.shape != (problem.n, problem.m):
            raise ModelError(
                f"expected a {problem.n} x {problem.m} table (jobs x machines), got shape {t.shape}",
                key="interaction.times",
            )
        for (i, j), v in np.ndenumerate(t):
            _check_time(v, f"interaction.times.{problem.jobs[i].name}[{j}]")

    def job_time(self, problem: Problem, i: int, j: int, alloc: Allocation) -> float:
        return float(self.times[i, j])

    def class_time(self, problem: Problem, k: int, j: int, class_alloc: Allocation) -> float:
        rows = [i for i, job in enumerate(problem.jobs) if job.cls == k]
        if not rows:
            # A ModelError with the key, so the games commands name the file.
            raise ModelError(
                f"class {problem.classes[k].name!r} has no jobs to take a time from (unrelated "
                "times are given per job; give the class a job or use a class-based kind)",
                key=f"classes[{k}]")
        return float(np.mean([self.times[i, j] / problem.jobs[i].work for i in rows]))

    def to_mapping(self, problem: Problem) -> dict:
        return {
            "kind": self.kind,
            "times": {job.name: [float(v) for v in self.times[i]] for i, job in enumerate(problem.jobs)},
        }


# ---------------------------------------------------------------- spatially classifiable


@dataclass(frozen=True)
class CountBased(Interaction):
    """Homogeneous sc (paper Eq. 7): ``times[k, n-1]`` is a class-k unit's time with n machines on k."""

    times: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    kind: ClassVar[str] = "count"

    def __post_init__(self) -> None:
        object.__setattr__(self, "times", _float_array(self.times, "interaction.times"))

    def validate(self, problem: Problem) -> None:
        t = np.asarray(self.times)
        if t.shape != (problem.K, problem.m):
            raise ModelError(
                f"expected one list of {problem.m} times (n = 1..{problem.m}) per class, got shape {t.shape}",
                key="interaction.times",
            )
        for (k, n), v in np.ndenumerate(t):
            _check_time(v, f"interaction.times.{problem.classes[k].name}[{n}]")

    def class_time(self, problem: Problem, k: int, j: int, class_alloc: Allocation) -> float:
        n = sum(1 for c in class_alloc if c == k)
        return float(self.times[k, max(n, 1) - 1])

    def frequencies(self) -> np.ndarray:
        """Completion frequencies ``c[k, n] = n / t[k, n]`` with a leading ``c[k, 0] = 0`` column."""
        return completion_frequencies(self.times)

    def to_mapping(self, problem: Problem) -> dict:
        return {
            "kind": self.kind,
            "times": {c.name: [float(v) for v in self.times[k]] for k, c in enumerate(problem.classes)},
        }


@dataclass(frozen=True)
class MachineCount(Interaction):
    """Heterogeneous sc: ``times[k, j, n-1]``, machine j's time on class k with n machines on k."""

    times: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0)))
    kind: ClassVar[str] = "machine_count"

    def __post_init__(self) -> None:
        object.__setattr__(self, "times", _float_array(self.times, "interaction.times"))

    def validate(self, problem: Problem) -> None:
        t = np.asarray(self.times)
        if t.shape != (problem.K, problem.m, problem.m):
            raise ModelError(
                f"expected per class and machine a list of {problem.m} times, got shape {t.shape}",
                key="interaction.times",
            )
        for (k, j, n), v in np.ndenumerate(t):
            key = f"interaction.times.{problem.classes[k].name}.{problem.machines[j].name}[{n}]"
            _check_time(v, key)

    def class_time(self, problem: Problem, k: int, j: int, class_alloc: Allocation) -> float:
        n = sum(1 for c in class_alloc if c == k)
        return float(self.times[k, j, max(n, 1) - 1])

    def to_mapping(self, problem: Problem) -> dict:
        return {
            "kind": self.kind,
            "times": {
                c.name: {mc.name: [float(v) for v in self.times[k, j]] for j, mc in enumerate(problem.machines)}
                for k, c in enumerate(problem.classes)
            },
        }


def all_class_allocations(m: int, n_classes: int, allow_idle: bool) -> Iterator[Allocation]:
    """Every class-allocation of m machines (with idle, all but the all-idle one).

    Examples
    --------
    >>> list(all_class_allocations(2, 2, False))
    [(0, 0), (0, 1), (1, 0), (1, 1)]
    >>> len(list(all_class_allocations(2, 2, True)))
    8
    """
    choices: list[int | None] = list(range(n_classes)) + ([None] if allow_idle else [])
    for alloc in itertools.product(choices, repeat=m):
        if any(c is not None for c in alloc):
            yield alloc


@dataclass(frozen=True)
class AllocationTable(Interaction):
    """An explicit table: class-allocation -> per-machine time (paper Tables 5 and 6).

    ``entries`` maps each allocation (tuple of class indices, ``None`` = idle) to a tuple of
    per-machine times; idle machines carry 0. The table must list every allocation.
    """

    entries: Mapping[Allocation, tuple[float, ...]] = field(default_factory=dict)
    kind: ClassVar[str] = "table"

    @property
    def spatially_classifiable(self) -> bool:  # type: ignore[override]
        """Whether each class's times depend only on the machines on that class."""
        groups: dict[tuple, tuple] = {}
        for alloc, times in self.entries.items():
            for j, k in enumerate(alloc):
                if k is None:
                    continue
                key = (j, k, tuple(jj for jj, kk in enumerate(alloc) if kk == k))
                if groups.setdefault(key, times[j]) != times[j]:
                    return False
        return True

    def validate(self, problem: Problem) -> None:
        expected = set(all_class_allocations(problem.m, problem.K, problem.allow_idle))
        for alloc, times in self.entries.items():
            label = _alloc_label(problem, alloc)
            if alloc not in expected:
                raise ModelError(
                    f"allocation {label} is not one of the {len(expected)} allocations of "
                    f"{problem.m} machines to {problem.K} classes"
                    + ("" if problem.allow_idle else " (idle is not allowed: set allow_idle = true)"),
                    key="interaction.entries",
                )
            if len(times) != problem.m:
                raise ModelError(
                    f"allocation {label}: expected {problem.m} times (one per machine), got {len(times)}",
                    key="interaction.entries",
                )
            for j, (k, v) in enumerate(zip(alloc, times, strict=True)):
                key = f"interaction.entries[{label}].times[{j}]"
                if k is None and float(v) != 0.0:
                    raise ModelError(f"machine {problem.machines[j].name} is idle: expected 0, got {v}", key=key)
                if k is not None:
                    _check_time(v, key)
        missing = expected - set(self.entries)
        if missing:
            shown = ", ".join(_alloc_label(problem, a) for a in sorted(missing, key=_sort_key)[:4])
            raise ModelError(
                f"the table misses {len(missing)} of {len(expected)} allocations, for example {shown}",
                key="interaction.entries",
            )

    def class_time(self, problem: Problem, k: int, j: int, class_alloc: Allocation) -> float:
        try:
            return float(self.entries[tuple(class_alloc)][j])
        except KeyError:
            # A ModelError with the key, so commands name the file (tavc nash --idle on a
            # table without idle entries).
            raise ModelError(
                f"the table defines no time for allocation {_alloc_label(problem, class_alloc)}"
                + ("" if problem.allow_idle else "; idle machines need allow_idle = true"),
                key="interaction.entries",
            ) from None

    def to_mapping(self, problem: Problem) -> dict:
        return {
            "kind": self.kind,
            "entries": [
                {
                    "allocation": [problem.class_name(k) for k in alloc],
                    "times": [float(v) for v in times],
                }
                for alloc, times in sorted(self.entries.items(), key=lambda kv: _sort_key(kv[0]))
            ],
        }


def _sort_key(alloc: Allocation) -> tuple:
    return tuple(-1 if k is None else k for k in alloc)


def _alloc_label(problem: Problem, alloc: Allocation) -> str:
    return "[" + ", ".join(problem.class_name(k) for k in alloc) + "]"


@dataclass(frozen=True)
class SubsetComponent:
    """One class's component: the set of machines on the class -> per-machine time."""

    times: Mapping[frozenset[int], Mapping[int, float]]

    def time(self, machines: frozenset[int], j: int) -> float:
        return float(self.times[machines][j])


@dataclass(frozen=True)
class Composition(Interaction):
    """sc composition: every class has its own independent component.

    ``components[k]`` is a :class:`CountBased`-style row (``("count", times[n-1])``), a
    machine-count block (``("machine_count", times[j, n-1])``) or a subset table
    (``("subset", SubsetComponent)``); only machines on class k enter class k's times.
    """

    components: tuple[tuple[str, object], ...] = ()
    kind: ClassVar[str] = "composition"

    def validate(self, problem: Problem) -> None:
        if len(self.components) != problem.K:
            raise ModelError(f"expected a component for each of the {problem.K} classes", key="interaction.classes")
        for k, (kind, data) in enumerate(self.components):
            key = f"interaction.classes.{problem.classes[k].name}"
            if kind == "count":
                _time_array(list(data), f"{key}.times", problem.m)
            elif kind == "machine_count":
                arr = np.asarray(data)
                if arr.shape != (problem.m, problem.m):
                    raise ModelError(f"expected a list of {problem.m} times per machine, got shape {arr.shape}", key=f"{key}.times")
                for (j, n), v in np.ndenumerate(arr):
                    _check_time(v, f"{key}.times.{problem.machines[j].name}[{n}]")
            elif kind == "subset":
                if not isinstance(data, SubsetComponent):
                    raise ModelError("expected a subset table", key=f"{key}.entries")
                subsets = [frozenset(s) for r in range(1, problem.m + 1) for s in itertools.combinations(range(problem.m), r)]
                missing = [s for s in subsets if s not in data.times]
                if missing:
                    names = ", ".join(problem.machines[j].name for j in sorted(missing[0]))
                    raise ModelError(
                        f"the subset table misses {len(missing)} of {len(subsets)} machine sets, for example [{names}]",
                        key=f"{key}.entries",
                    )
                for s, per in data.times.items():
                    if set(per) != set(s):
                        raise ModelError("expected one time per listed machine", key=f"{key}.entries")
                    for j, v in per.items():
                        _check_time(v, f"{key}.entries[{problem.machines[j].name}]")
            else:
                raise ModelError(f"expected kind count, machine_count or subset, got {kind!r}", key=f"{key}.kind")

    def class_time(self, problem: Problem, k: int, j: int, class_alloc: Allocation) -> float:
        kind, data = self.components[k]
        on_k = frozenset(jj for jj, c in enumerate(class_alloc) if c == k)
        n = max(len(on_k), 1)
        if kind == "count":
            return float(data[n - 1])  # type: ignore[index]
        if kind == "machine_count":
            return float(np.asarray(data)[j, n - 1])
        return data.time(on_k or frozenset({j}), j)  # type: ignore[union-attr]

    def to_mapping(self, problem: Problem) -> dict:
        classes: dict[str, dict] = {}
        for k, (kind, data) in enumerate(self.components):
            name = problem.classes[k].name
            if kind == "count":
                classes[name] = {"kind": kind, "times": [float(v) for v in data]}  # type: ignore[union-attr]
            elif kind == "machine_count":
                arr = np.asarray(data)
                classes[name] = {"kind": kind, "times": {mc.name: [float(v) for v in arr[j]] for j, mc in enumerate(problem.machines)}}
            else:
                classes[name] = {
                    "kind": kind,
                    "entries": [
                        {"machines": [problem.machines[j].name for j in sorted(s)], "times": [float(per[j]) for j in sorted(s)]}
                        for s, per in sorted(data.times.items(), key=lambda kv: (len(kv[0]), sorted(kv[0])))  # type: ignore[union-attr]
                    ],
                }
        return {"kind": self.kind, "classes": classes}


@dataclass(frozen=True)
class FunctionInteraction(Interaction):
    """A Python callable ``fn(problem, i, j, alloc) -> time`` (for code, never from files).

    Examples
    --------
    >>> from tavc_sched.model import Problem, Machine, TaskClass, Job
    >>> g = FunctionInteraction(lambda p, i, j, a: 2.0 + sum(x is not None for x in a))
    >>> p = Problem(machines=(Machine("m1"), Machine("m2")), classes=(TaskClass("k"),),
    ...             jobs=(Job("J1"), Job("J2")), interaction=g)
    >>> p.time(0, 0, (0, 1))
    4.0
    """

    fn: Callable[..., float] = field(default=lambda p, i, j, a: 1.0)
    sc: bool = False
    kind: ClassVar[str] = "function"

    @property
    def spatially_classifiable(self) -> bool:  # type: ignore[override]
        return self.sc

    def job_time(self, problem: Problem, i: int, j: int, alloc: Allocation) -> float:
        return float(self.fn(problem, i, j, tuple(alloc)))

    def class_time(self, problem: Problem, k: int, j: int, class_alloc: Allocation) -> float:
        raise TavcError("a function interaction defines job times only; it has no class times")

    def to_mapping(self, problem: Problem) -> dict:
        raise TavcError("a function interaction cannot be written to a model file")


KINDS: dict[str, type[Interaction]] = {
    cls.kind: cls
    for cls in (Identical, Uniform, Unrelated, CountBased, MachineCount, AllocationTable, Composition, FunctionInteraction)
}
