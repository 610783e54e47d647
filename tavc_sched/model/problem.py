"""The problem model: machines, task classes, jobs and an interaction function.

One :class:`Problem` feeds all three parts of the toolkit. Machines are robots, classes
are task classes (circuits) with a value ``w``, jobs are tasks with a weight, a class and
a processing requirement (``work``). The interaction function (see
:mod:`tavc_sched.model.interaction`) says how long a job takes under an allocation.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from tavc_sched._errors import ModelError, TavcError
from tavc_sched.model._check import check_index
from tavc_sched.model._limits import check_magnitude
from tavc_sched.model.interaction import (
    Allocation,
    CountBased,
    Identical,
    Interaction,
    Uniform,
    Unrelated,
)


def _number(value: object, key: str) -> float:
    # bool is an int, and a string of digits converts: neither is a number here.
    if isinstance(value, bool | str | bytes):
        raise ModelError(f"expected a number, got {value!r}", key=key)
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise ModelError(f"expected a number, got {value!r}", key=key) from None


def _positive(value: object, key: str) -> float:
    v = _number(value, key)
    if not math.isfinite(v) or v <= 0:
        raise ModelError(f"expected a positive finite number, got {value!r}", key=key)
    return check_magnitude(v, key, key)  # the key is what it is: "weight", "work", "speed"


def _finite(value: object, key: str) -> float:
    v = _number(value, key)
    if not math.isfinite(v):
        raise ModelError(f"expected a finite number, got {value!r}", key=key)
    return check_magnitude(v, key, key)


def _name(value: object, key: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ModelError(f"expected a non-empty name, got {value!r}", key=key)
    if value.lower() in {"idle", "none", "-"}:
        raise ModelError(f"{value!r} is reserved for an idle machine", key=key)
    return value


@dataclass(frozen=True)
class Machine:
    """A machine (robot) with an optional speed (uniform machines ``Q``).

    Examples
    --------
    >>> Machine("r1", speed=0.25).speed
    0.25
    """

    name: str
    speed: float = 1.0

    def __post_init__(self) -> None:
        _name(self.name, "name")
        object.__setattr__(self, "speed", _positive(self.speed, "speed"))


@dataclass(frozen=True)
class TaskClass:
    """A task class (for robots: a circuit) with its value ``w`` (paper Eq. 8)."""

    name: str
    value: float = 1.0

    def __post_init__(self) -> None:
        _name(self.name, "name")
        object.__setattr__(self, "value", _finite(self.value, "value"))


@dataclass(frozen=True)
class Job:
    """A job: weight ``w_i``, class ``cls`` and processing requirement ``work``.

    ``cls`` is a class index or a class name; a :class:`Problem` turns a name into the
    index of that class (so ``problem.jobs[i].cls`` is always an index).

    Examples
    --------
    >>> Job("J1", cls=1).cls, Job("J2", cls="heavy").cls
    (1, 'heavy')
    """

    name: str
    weight: float = 1.0
    cls: int | str = 0
    work: float = 1.0

    def __post_init__(self) -> None:
        _name(self.name, "name")
        object.__setattr__(self, "weight", _positive(self.weight, "weight"))
        object.__setattr__(self, "work", _positive(self.work, "work"))
        if isinstance(self.cls, str):
            if not self.cls.strip():
                raise ModelError(f"expected a class name or index, got {self.cls!r}", key="class")
        elif isinstance(self.cls, bool) or not isinstance(self.cls, int | np.integer) or self.cls < 0:
            raise ModelError(f"expected a class index or name, got {self.cls!r}", key="class")


@functools.lru_cache(maxsize=64)
def _entries(n: int) -> frozenset:
    """The valid entries of an allocation over ``n`` jobs or classes: ``0..n-1`` and None."""
    return frozenset(range(n)) | {None}


def _unique(names: Sequence[str], key: str) -> None:
    seen: set[str] = set()
    for idx, name in enumerate(names):
        if name in seen:
            raise ModelError(f"duplicate name {name!r}", key=f"{key}[{idx}].name")
        seen.add(name)


@dataclass(frozen=True)
class Problem:
    """An ``alpha|beta|gamma`` scheduling problem with an interaction function.

    Examples
    --------
    Two identical machines and three jobs (``P2||sum wC``):

    >>> p = Problem(machines=(Machine("m1"), Machine("m2")), classes=(TaskClass("k"),),
    ...             jobs=(Job("J1", work=3), Job("J2", work=1), Job("J3", work=2)))
    >>> p.m, p.n, p.K, p.interaction.kind
    (2, 3, 1, 'identical')
    >>> p.time(0, 1, (None, 0))
    3.0
    """

    machines: tuple[Machine, ...]
    classes: tuple[TaskClass, ...] = (TaskClass("default"),)
    jobs: tuple[Job, ...] = ()
    interaction: Interaction = field(default_factory=Identical)
    allow_idle: bool = False
    name: str = "problem"
    description: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "machines", tuple(self.machines))
        object.__setattr__(self, "classes", tuple(self.classes))
        object.__setattr__(self, "jobs", tuple(self.jobs))
        if not self.machines:
            raise ModelError("expected at least one machine", key="machines")
        if not self.classes:
            raise ModelError("expected at least one class", key="classes")
        _unique([m.name for m in self.machines], "machines")
        _unique([c.name for c in self.classes], "classes")
        _unique([j.name for j in self.jobs], "jobs")
        # Jobs may name their class; store the index, which every solver works with.
        by_name = {c.name: k for k, c in enumerate(self.classes)}
        jobs = []
        for idx, job in enumerate(self.jobs):
            if isinstance(job.cls, str):
                if job.cls not in by_name:
                    raise ModelError(f"unknown class {job.cls!r}; known: {', '.join(by_name)}",
                                     key=f"jobs[{idx}].class")
                job = dataclasses.replace(job, cls=by_name[job.cls])
            jobs.append(job)
        object.__setattr__(self, "jobs", tuple(jobs))
        for idx, job in enumerate(self.jobs):
            if job.cls >= self.K:
                raise ModelError(f"class index {job.cls} out of range (K = {self.K})", key=f"jobs[{idx}].class")
        self.interaction.validate(self)

    # ----------------------------------------------------------- sizes and names
    @property
    def m(self) -> int:
        """Number of machines."""
        return len(self.machines)

    @property
    def n(self) -> int:
        """Number of jobs."""
        return len(self.jobs)

    @property
    def K(self) -> int:  # noqa: N802 -- the paper's symbol
        """Number of task classes."""
        return len(self.classes)

    @property
    def weights(self) -> np.ndarray:
        """Job weights as an array."""
        return np.array([j.weight for j in self.jobs], dtype=float)

    @property
    def values(self) -> np.ndarray:
        """Class values ``w_k`` as an array."""
        return np.array([c.value for c in self.classes], dtype=float)

    @property
    def job_classes(self) -> list[str]:
        """The class name of every job, in job order (beside the indices ``job.cls``).

        Examples
        --------
        >>> p = Problem(machines=(Machine("m"),), classes=(TaskClass("a"), TaskClass("b")),
        ...             jobs=(Job("J1", cls="b"), Job("J2", cls=0)))
        >>> p.jobs[0].cls, p.job_classes
        (1, ['b', 'a'])
        """
        return [self.classes[j.cls].name for j in self.jobs]

    def class_name(self, k: int | None) -> str:
        """Name of class ``k`` (``"idle"`` for ``None``)."""
        return "idle" if k is None else self.classes[k].name

    def index(self, kind: str, name: str) -> int:
        """Index of the machine, class or job called ``name``.

        Examples
        --------
        >>> p = Problem(machines=(Machine("a"), Machine("b")))
        >>> p.index("machine", "b")
        1
        """
        items = {"machine": self.machines, "class": self.classes, "job": self.jobs}[kind]
        for idx, item in enumerate(items):
            if item.name == name:
                return idx
        known = ", ".join(i.name for i in items)
        raise ModelError(f"unknown {kind} {name!r}; known: {known}")

    # ----------------------------------------------------------- classification
    @property
    def is_classical(self) -> bool:
        """Whether ``g`` ignores the allocation (``P``, ``Q`` or ``R``)."""
        return not self.interaction.depends_on_allocation

    @property
    def is_sc(self) -> bool:
        """Whether jobs are spatially classifiable (times depend only on their own class)."""
        return self.interaction.depends_on_allocation and bool(self.interaction.spatially_classifiable)

    @property
    def is_homogeneous_sc(self) -> bool:
        """Whether times depend only on the number of machines on the class (paper Eq. 7)."""
        return isinstance(self.interaction, CountBased)

    # ----------------------------------------------------------- times
    def time(self, i: int, j: int, alloc: Allocation) -> float:
        """``g_ij(A)``: time of job ``i`` on machine ``j`` if job-allocation ``alloc`` held throughout.

        ``alloc`` has one entry per machine: a job index or ``None`` (idle).

        Examples
        --------
        >>> p = Problem(machines=(Machine("m1"), Machine("m2")), jobs=(Job("J1", work=3),))
        >>> p.time(0, 1, (None, 0))
        3.0
        >>> p.time(0, 0, (None, 0))
        Traceback (most recent call last):
        ...
        tavc_sched._errors.ModelError: alloc: the allocation puts idle on machine m1, not job J1
        """
        if self._plain(i, j, alloc, len(self.jobs)):
            return self.interaction.job_time(self, i, j, alloc)
        alloc = self._allocation(alloc, "alloc", "job", self.jobs)
        check_index(i, "i", self.n, "job", lambda: [x.name for x in self.jobs])
        self._on_machine(i, j, alloc, "alloc", "job", self.jobs)
        return self.interaction.job_time(self, i, j, alloc)

    def class_time(self, k: int, j: int, class_alloc: Allocation) -> float:
        """Time of a unit-work class-``k`` job on machine ``j`` under ``class_alloc`` (for games).

        ``class_alloc`` has one entry per machine: a class index or ``None`` (idle), and
        puts class ``k`` on machine ``j``.

        Examples
        --------
        >>> from tavc_sched.model import load_problem, model_path
        >>> t5 = load_problem(model_path("paper/table5.toml"))
        >>> t5.class_time(0, 0, (0, 1))
        5.0
        >>> t5.class_time(0, 0, (0,))
        Traceback (most recent call last):
        ...
        tavc_sched._errors.ModelError: class_alloc: expected one entry per machine (2: m1, m2), got 1
        >>> t5.class_time(5, 0, (5, 0))
        Traceback (most recent call last):
        ...
        tavc_sched._errors.ModelError: class_alloc[0]: expected a class index 0..1 (k1, k2) or None (idle), got 5
        """
        if self._plain(k, j, class_alloc, len(self.classes)):
            return self.interaction.class_time(self, k, j, class_alloc)
        alloc = self._allocation(class_alloc, "class_alloc", "class", self.classes)
        check_index(k, "k", self.K, "class", lambda: [c.name for c in self.classes])
        self._on_machine(k, j, alloc, "class_alloc", "class", self.classes)
        return self.interaction.class_time(self, k, j, alloc)

    def _plain(self, x: object, j: object, alloc: object, n_items: int) -> bool:
        """The common, valid call in a few cheap tests (evaluate and the solvers make it
        per event): plain ints, a tuple of the right length whose entries are indices or
        None, and ``x`` on machine ``j``. Anything else takes the checks with messages."""
        m = len(self.machines)
        return (type(alloc) is tuple and len(alloc) == m and type(j) is int and 0 <= j < m
                and type(x) is int and alloc[j] == x and _entries(n_items).issuperset(alloc))

    def _allocation(self, alloc: object, name: str, what: str, items: Sequence) -> Allocation:
        """``alloc`` as a tuple of one index (or None) per machine, or a clear error."""
        if isinstance(alloc, str | bytes) or not isinstance(alloc, Sequence | np.ndarray):
            raise TypeError(f"{name} must be a sequence of {what} indices (or None), one per "
                            f"machine, got {type(alloc).__name__} {alloc!r}")
        out = tuple(alloc)
        if len(out) != self.m:
            machines = ", ".join(mc.name for mc in self.machines)
            raise ModelError(f"expected one entry per machine ({self.m}: {machines}), got {len(out)}",
                             key=name)
        for pos, x in enumerate(out):
            if x is None:
                continue
            if isinstance(x, bool) or not isinstance(x, int | np.integer):
                hint = f"; use problem.index({what!r}, {x!r})" if isinstance(x, str) else ""
                raise TypeError(f"{name}[{pos}] must be a {what} index or None (idle), got "
                                f"{type(x).__name__} {x!r}{hint}")
            if not 0 <= x < len(items):
                listed = ", ".join(it.name for it in items)
                raise ModelError(f"expected a {what} index 0..{len(items) - 1} ({listed}) or None "
                                 f"(idle), got {x!r}", key=f"{name}[{pos}]")
        return out

    def _on_machine(self, x: int, j: object, alloc: Allocation, name: str, what: str,
                    items: Sequence) -> None:
        check_index(j, "j", self.m, "machine", lambda: [mc.name for mc in self.machines])
        if alloc[j] != x:
            there = "idle" if alloc[j] is None else f"{what} {items[alloc[j]].name}"
            raise ModelError(f"the allocation puts {there} on machine {self.machines[j].name}, "
                             f"not {what} {items[x].name}", key=name)

    def processing_matrix(self) -> np.ndarray:
        """The ``p_ij`` table (jobs x machines) of a classical problem.

        Examples
        --------
        >>> p = Problem(machines=(Machine("a", 1.0), Machine("b", 2.0)),
        ...             jobs=(Job("J1", work=4),), interaction=Uniform())
        >>> p.processing_matrix().tolist()
        [[4.0, 2.0]]
        """
        if not self.is_classical:
            raise TavcError(f"a {self.interaction.kind!r} interaction has no allocation-free p_ij table")
        if isinstance(self.interaction, Unrelated):
            return np.asarray(self.interaction.times, dtype=float).copy()
        work = np.array([j.work for j in self.jobs], dtype=float)[:, None]
        if isinstance(self.interaction, Uniform):
            return work / np.array([m.speed for m in self.machines], dtype=float)[None, :]
        return np.repeat(work, self.m, axis=1)

    # ----------------------------------------------------------- constructors
    def replace(self, **changes) -> Problem:
        """A validated copy with some fields changed (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_completion_frequencies(
        cls,
        c: np.ndarray,
        values: Sequence[float],
        *,
        class_names: Sequence[str] | None = None,
        n_machines: int | None = None,
        name: str = "measured",
    ) -> Problem:
        """A count-based problem from completion frequencies ``c[k, n]``.

        ``c[k, n]`` is the number of class-k completions per unit time with n machines on
        class k (``c[:, 0] = 0``); each machine then takes ``t = n / c[k, n]`` per task.

        Examples
        --------
        Two circuits; one robot completes 50 tasks an hour, two complete 90:

        >>> p = Problem.from_completion_frequencies([[0, 50, 90], [0, 50, 90]], [2200, 2000])
        >>> round(p.class_time(0, 0, (0, 0)), 6)   # 2 / 90 hours per task
        0.022222
        """
        c = np.asarray(c, dtype=float)
        if c.ndim != 2 or c.shape[1] < 2:
            raise ModelError(f"expected c[k, n] with n = 0..N, got shape {c.shape}", key="frequencies")
        N = c.shape[1] - 1
        m = N if n_machines is None else int(n_machines)
        if m > N:
            raise ModelError(f"c covers n = 1..{N} only, but {m} machines were asked for", key="frequencies")
        freqs = c[:, 1 : m + 1]
        if not np.all(np.isfinite(freqs)) or np.any(freqs <= 0):
            raise ModelError("expected positive finite completion frequencies for n >= 1", key="frequencies")
        times = np.arange(1, m + 1)[None, :] / freqs
        names = list(class_names) if class_names is not None else [f"k{k + 1}" for k in range(c.shape[0])]
        if len(names) != c.shape[0] or len(values) != c.shape[0]:
            raise ModelError("expected one name and one value per class", key="classes")
        return cls(
            machines=tuple(Machine(f"m{j + 1}") for j in range(m)),
            classes=tuple(TaskClass(nm, float(v)) for nm, v in zip(names, values, strict=True)),
            interaction=CountBased(times),
            name=name,
        )
