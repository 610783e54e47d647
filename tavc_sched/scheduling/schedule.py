"""The :class:`Schedule` value: per machine an ordered list of jobs, with optional waits.

A schedule does not fix completion times. Under the rate reading of the interaction
function (``docs/scheduling.md``) a job's duration depends on what the other machines do
while it runs, so completion times only exist once :func:`~tavc_sched.scheduling.semantics.evaluate`
has swept the schedule against a problem. What a schedule *does* fix is, per machine, the
order of its jobs and when each job may start:

* as soon as the machine is free (the default);
* no earlier than a given time (``not_before``, an explicit start time);
* no earlier than the completion of some other jobs (``after``, "wait for job X").

Jobs are referred to by index inside a :class:`Schedule`; :meth:`Schedule.from_mapping`
and :meth:`Schedule.to_mapping` translate to and from the names a problem file uses.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from tavc_sched._errors import ModelError
from tavc_sched.model._limits import check_magnitude

__all__ = ["Step", "Schedule", "validate_schedule"]


@dataclass(frozen=True)
class Step:
    """One entry of a machine's sequence: a job and the conditions for starting it.

    Parameters
    ----------
    job
        Index of the job in ``problem.jobs``.
    not_before
        Earliest start time (an explicit start time when the machine is free by then).
    after
        Indices of jobs whose completion this job waits for (any machine).

    Examples
    --------
    >>> Step(2, not_before=1.5, after=(0,))
    Step(job=2, not_before=1.5, after=(0,))
    """

    job: int
    not_before: float = 0.0
    after: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if isinstance(self.job, bool) or not isinstance(self.job, int) or self.job < 0:
            raise ModelError(f"expected a job index >= 0, got {self.job!r}", key="job")
        if isinstance(self.not_before, bool | str | bytes):
            raise ModelError(f"expected a time >= 0, got {self.not_before!r}", key="not_before")
        nb = float(self.not_before)
        if not math.isfinite(nb) or nb < 0:
            raise ModelError(
                f"expected a finite time >= 0, got {self.not_before!r}", key="not_before"
            )
        object.__setattr__(self, "not_before", check_magnitude(nb, "not_before", "time"))
        after = tuple(self.after)
        for a in after:
            if isinstance(a, bool) or not isinstance(a, int) or a < 0:
                raise ModelError(f"expected job indices >= 0, got {a!r}", key="after")
        if self.job in after:
            raise ModelError(f"job {self.job} cannot wait for its own completion", key="after")
        object.__setattr__(self, "after", after)


def _as_step(entry: Step | int) -> Step:
    return entry if isinstance(entry, Step) else Step(entry)


@dataclass(frozen=True)
class Schedule:
    """Per machine, the ordered jobs it processes (non-preemptively, one at a time).

    Parameters
    ----------
    sequences
        One sequence per machine (``len(sequences) == problem.m``); entries are
        :class:`Step` values or bare job indices (start as soon as the machine is free).

    Examples
    --------
    >>> s = Schedule([[0, 2], [Step(1, after=(0,))]])
    >>> s.m, s.jobs
    (2, (0, 2, 1))
    >>> s.machine_of(1)
    1
    """

    sequences: tuple[tuple[Step, ...], ...] = field()

    def __post_init__(self) -> None:
        seqs = tuple(tuple(_as_step(e) for e in seq) for seq in self.sequences)
        object.__setattr__(self, "sequences", seqs)
        seen: dict[int, int] = {}
        for j, seq in enumerate(seqs):
            for step in seq:
                if step.job in seen:
                    raise ModelError(
                        # Indices: a Schedule does not know the names (from_mapping and
                        # the CLI name the job before getting here).
                        f"job index {step.job} appears more than once (machine indices "
                        f"{seen[step.job]} and {j})",
                        key="schedule",
                    )
                seen[step.job] = j

    @property
    def m(self) -> int:
        """Number of machines the schedule covers."""
        return len(self.sequences)

    @property
    def jobs(self) -> tuple[int, ...]:
        """All scheduled job indices, machine by machine."""
        return tuple(step.job for seq in self.sequences for step in seq)

    def names(self, problem: Any) -> dict[str, list[str]]:
        """The schedule by name: machine name -> its job names in order (indices stay).

        Waits (``not_before``, ``after``) are left out; :meth:`to_mapping` keeps them.

        Examples
        --------
        >>> from types import SimpleNamespace as NS
        >>> prob = NS(machines=[NS(name="M1"), NS(name="M2")], jobs=[NS(name="a"), NS(name="b")])
        >>> Schedule([[1, 0], []]).names(prob)
        {'M1': ['b', 'a'], 'M2': []}
        """
        return {problem.machines[j].name: [problem.jobs[step.job].name for step in seq]
                for j, seq in enumerate(self.sequences)}

    def machine_of(self, job: int) -> int:
        """Return the machine index that processes ``job``."""
        for j, seq in enumerate(self.sequences):
            if any(step.job == job for step in seq):
                return j
        raise KeyError(job)

    @classmethod
    def from_mapping(
        cls, problem: Any, mapping: Mapping[str, Any], *, file: str | None = None
    ) -> Schedule:
        """Build a schedule from names: ``{machine name: [job name | {job=, not_before=, after=}]}``.

        This is the ``[schedule]`` table of a schedule file (``docs/scheduling.md``).
        Machines that are not listed get no jobs.

        Examples
        --------
        >>> from types import SimpleNamespace as NS
        >>> prob = NS(machines=[NS(name="M1"), NS(name="M2")], jobs=[NS(name="a"), NS(name="b")])
        >>> Schedule.from_mapping(prob, {"M1": ["a"], "M2": [{"job": "b", "after": ["a"]}]}).sequences[1]
        (Step(job=1, not_before=0.0, after=(0,)),)
        """
        machine_index = {mach.name: j for j, mach in enumerate(problem.machines)}
        job_index = {job.name: i for i, job in enumerate(problem.jobs)}
        seqs: list[list[Step]] = [[] for _ in problem.machines]
        if not isinstance(mapping, Mapping):
            raise ModelError("expected a table {machine name = [jobs]}", file=file, key="schedule")
        placed: dict[int, str] = {}  # job index -> machine name, to name a repeated job

        def place(mname: str, step: Step, key: str) -> None:
            if step.job in placed:
                where = (f"machine {mname} twice" if placed[step.job] == mname
                         else f"machines {placed[step.job]} and {mname}")
                raise ModelError(
                    f"job {problem.jobs[step.job].name!r} appears more than once (on {where}); "
                    "expected each job exactly once", file=file, key=key)
            placed[step.job] = mname
            seqs[machine_index[mname]].append(step)

        def job_of(name: Any, key: str) -> int:
            if not isinstance(name, str) or name not in job_index:
                raise ModelError(
                    f"unknown job {name!r}; the problem's jobs are {sorted(job_index)}",
                    file=file,
                    key=key,
                )
            return job_index[name]

        for mname, entries in mapping.items():
            key = f"schedule.{mname}"
            if mname not in machine_index:
                raise ModelError(
                    f"unknown machine {mname!r}; the problem's machines are {sorted(machine_index)}",
                    file=file,
                    key=key,
                )
            if isinstance(entries, str) or not isinstance(entries, Sequence):
                raise ModelError("expected a list of jobs", file=file, key=key)
            for pos, entry in enumerate(entries):
                ekey = f"{key}[{pos}]"
                if isinstance(entry, str):
                    place(mname, Step(job_of(entry, ekey)), ekey)
                    continue
                if not isinstance(entry, Mapping) or "job" not in entry:
                    raise ModelError(
                        "expected a job name or a table {job = NAME, not_before = T, after = [NAMES]}",
                        file=file,
                        key=ekey,
                    )
                unknown = set(entry) - {"job", "not_before", "after"}
                if unknown:
                    raise ModelError(
                        f"unknown keys {sorted(unknown)}; allowed: job, not_before, after",
                        file=file,
                        key=ekey,
                    )
                after = entry.get("after", [])
                if isinstance(after, str):
                    after = [after]
                if not isinstance(after, list):
                    raise ModelError(f"expected a list of job names, got {after!r}", file=file,
                                     key=f"{ekey}.after")
                nb = entry.get("not_before", 0.0)
                if isinstance(nb, bool) or not isinstance(nb, int | float) or not nb >= 0:
                    raise ModelError(
                        f"expected a time >= 0, got {nb!r}", file=file, key=f"{ekey}.not_before"
                    )
                try:
                    step = Step(
                        job_of(entry["job"], f"{ekey}.job"),
                        not_before=float(nb),
                        after=tuple(job_of(a, f"{ekey}.after") for a in after),
                    )
                except ModelError as exc:
                    if exc.file is not None:
                        raise
                    raise ModelError(exc.reason, file=file, key=f"{ekey}.{exc.key}") from None
                place(mname, step, ekey)
        try:
            return cls(seqs)
        except ModelError as exc:
            raise ModelError(exc.reason, file=file, key="schedule") from None

    def to_mapping(self, problem: Any) -> dict[str, list[Any]]:
        """Return the schedule by names, in the format :meth:`from_mapping` reads.

        Examples
        --------
        >>> from types import SimpleNamespace as NS
        >>> prob = NS(machines=[NS(name="M1")], jobs=[NS(name="a"), NS(name="b")])
        >>> Schedule([[1, Step(0, not_before=2.0)]]).to_mapping(prob)
        {'M1': ['b', {'job': 'a', 'not_before': 2.0}]}
        """
        out: dict[str, list[Any]] = {}
        for mach, seq in zip(problem.machines, self.sequences, strict=False):
            entries: list[Any] = []
            for step in seq:
                name = problem.jobs[step.job].name
                if step.not_before == 0.0 and not step.after:
                    entries.append(name)
                    continue
                entry: dict[str, Any] = {"job": name}
                if step.not_before:
                    entry["not_before"] = step.not_before
                if step.after:
                    entry["after"] = [problem.jobs[a].name for a in step.after]
                entries.append(entry)
            out[mach.name] = entries
        return out


def validate_schedule(problem: Any, schedule: Schedule) -> None:
    """Check that ``schedule`` fits ``problem``: one sequence per machine, each job exactly once.

    Raises
    ------
    ModelError
        With a message naming the offending machine count or jobs.

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> prob = NS(m=1, n=2, machines=[NS(name="M1")], jobs=[NS(name="a"), NS(name="b")])
    >>> validate_schedule(prob, Schedule([[0]]))
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: schedule: jobs never scheduled: ['b']
    """
    if schedule.m != problem.m:
        raise ModelError(
            f"the schedule has {schedule.m} machine sequences, the problem {problem.m} machines",
            key="schedule",
        )
    jobs = schedule.jobs
    unknown = sorted(i for i in jobs if i >= problem.n)
    if unknown:
        raise ModelError(
            f"job indices {unknown} do not exist (the problem has {problem.n} jobs)", key="schedule"
        )
    missing = sorted(set(range(problem.n)) - set(jobs))
    if missing:
        names = [problem.jobs[i].name for i in missing]
        raise ModelError(f"jobs never scheduled: {names}", key="schedule")
    for seq in schedule.sequences:
        for step in seq:
            bad = [a for a in step.after if a >= problem.n]
            if bad:
                raise ModelError(
                    f"job {problem.jobs[step.job].name!r} waits for unknown job indices {bad}",
                    key="schedule",
                )
