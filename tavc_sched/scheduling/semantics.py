"""Exact evaluation of a schedule under the rate reading of the interaction function.

``problem.time(i, j, A)`` is the time job ``i`` would take on machine ``j`` if the
allocation ``A`` held throughout (``DESIGN.md``). While ``A`` holds, the job progresses at
rate ``1 / g_ij(A)`` and it completes when its progress reaches 1. The allocation changes
only when a job starts or completes, so rates are piecewise constant and an event-driven
sweep computes completion times exactly (up to floating point): at each event, start every
job whose machine is free and whose wait conditions hold, compute every running job's
finishing time under the new allocation, and jump to the earliest finish or the earliest
pending ``not_before``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from tavc_sched._errors import ModelError
from tavc_sched.scheduling.schedule import Schedule, validate_schedule

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["Slice", "Evaluation", "evaluate", "IDLE"]

#: How an idle machine is shown in allocation tables (the paper's empty set).
IDLE = "∅"

#: Jobs whose finishing times differ by less than this (relative) complete together; without
#: it, two jobs that finish "at once" by different float paths would create a slice of
#: length 1e-16 with an allocation that never really held.
_SIMULTANEOUS = 1e-12


@dataclass(frozen=True)
class Slice:
    """An interval ``[t0, t1)`` during which the allocation stays ``allocation``.

    ``allocation[j]`` is the job index on machine ``j`` or ``None`` (idle).
    """

    t0: float
    t1: float
    allocation: tuple[int | None, ...]


@dataclass(frozen=True)
class Evaluation:
    """What a schedule does on a problem: times, objective and the allocation over time.

    Attributes
    ----------
    start, completion
        Per job index, start and completion time.
    machine
        Per job index, the machine index that processes it.
    objective
        ``Σ w_i C_i``.
    makespan
        ``max_i C_i`` (0 for a problem without jobs).
    slices
        Consecutive allocation slices covering ``[0, makespan)``.
    """

    problem: Any = field(repr=False)
    schedule: Schedule
    start: np.ndarray
    completion: np.ndarray
    machine: np.ndarray
    objective: float
    makespan: float
    slices: tuple[Slice, ...]

    @property
    def completion_times(self) -> dict[str, float]:
        """Job name -> completion time."""
        return {
            job.name: float(c) for job, c in zip(self.problem.jobs, self.completion, strict=True)
        }

    def to_dict(self) -> dict[str, Any]:
        """The evaluation as JSON-able data (what ``tavc evaluate --json`` prints besides
        the problem's name and the objective): the schedule per machine, each job's
        completion time, the makespan and the allocation slices by machine and job name.

        Examples
        --------
        >>> from types import SimpleNamespace as NS
        >>> prob = NS(m=1, n=1, machines=[NS(name="M1")], jobs=[NS(name="a", weight=2.0)],
        ...           time=lambda i, j, A: 3.0)
        >>> evaluate(prob, Schedule([[0]])).to_dict()["completion_times"]
        {'a': 3.0}
        """
        problem = self.problem
        return {
            "schedule": self.per_machine(),
            "completion_times": self.completion_times,
            "makespan": self.makespan,
            "allocation_slices": [
                {"t0": s.t0, "t1": s.t1,
                 "allocation": {mach.name: None if i is None else problem.jobs[i].name
                                for mach, i in zip(problem.machines, s.allocation, strict=True)}}
                for s in self.slices
            ],
        }

    def allocation_at(self, t: float) -> tuple[int | None, ...]:
        """Return the allocation in force at time ``t`` (all idle outside ``[0, makespan)``)."""
        for s in self.slices:
            if s.t0 <= t < s.t1:
                return s.allocation
        return (None,) * self.problem.m

    def allocation_table(self) -> pd.DataFrame:
        """Allocation slices as a table: ``t0``, ``t1``, then one column per machine name.

        Entries are job names or ``"∅"`` for an idle machine (paper Fig. 1, Eqs. 1-2).
        """
        names = [mach.name for mach in self.problem.machines]
        rows = []
        for s in self.slices:
            row: dict[str, Any] = {"t0": s.t0, "t1": s.t1}
            for name, entry in zip(names, s.allocation, strict=True):
                row[name] = IDLE if entry is None else self.problem.jobs[entry].name
            rows.append(row)
        return pd.DataFrame(rows, columns=["t0", "t1", *names])

    def gantt(self) -> pd.DataFrame:
        """One row per job: ``machine``, ``job``, ``start``, ``end`` (names and times), by machine then start."""
        rows = [
            {
                "machine": self.problem.machines[int(self.machine[i])].name,
                "job": job.name,
                "start": float(self.start[i]),
                "end": float(self.completion[i]),
            }
            for i, job in enumerate(self.problem.jobs)
        ]
        df = pd.DataFrame(rows, columns=["machine", "job", "start", "end"])
        order = {mach.name: j for j, mach in enumerate(self.problem.machines)}
        key = df["machine"].map(order)
        return (
            df.assign(_m=key)
            .sort_values(["_m", "start"], kind="stable")
            .drop(columns="_m")
            .reset_index(drop=True)
        )

    def per_machine(self) -> dict[str, list[dict[str, Any]]]:
        """Machine name -> list of ``{job, start, end}`` in processing order (the CLI's JSON)."""
        out: dict[str, list[dict[str, Any]]] = {mach.name: [] for mach in self.problem.machines}
        for row in self.gantt().itertuples(index=False):
            out[row.machine].append({"job": row.job, "start": row.start, "end": row.end})
        return out

    def figure(self, view: str = "machine") -> Figure:
        """Gantt chart (``view="machine"`` or ``"job"``) with allocation slices as dashed lines."""
        from tavc_sched.scheduling.gantt import plot_gantt

        return plot_gantt(self, view=view)


def _finish_times(problem: Any, alloc: tuple[int | None, ...], remaining: list[float],
                  t: float) -> list[float]:
    """When each running job would finish if ``alloc`` held on (``inf``: idle machine):
    its remaining fraction of work at the rate ``g(A)`` gives it."""
    finish = [math.inf] * len(alloc)
    for j, i in enumerate(alloc):
        if i is None:
            continue
        g = float(problem.time(i, j, alloc))
        if not g > 0:
            raise ModelError(
                f"the interaction function gave time {g!r} for job {problem.jobs[i].name!r} on "
                f"machine {problem.machines[j].name!r} under allocation {alloc}; expected > 0",
                key="interaction",
            )
        finish[j] = t + remaining[j] * g
    return finish


def _deadlock(problem: Any, seqs: Any, pos: list[int], running: list[int | None],
              t: float) -> ModelError:
    stuck = [
        f"{problem.machines[j].name} waits to start {problem.jobs[seqs[j][pos[j]].job].name}"
        for j in range(problem.m)
        if running[j] is None and pos[j] < len(seqs[j])
    ]
    return ModelError(
        f"the schedule deadlocks at time {t:g}: {'; '.join(stuck)} (circular or impossible waits)",
        key="schedule",
    )


def evaluate(problem: Any, schedule: Schedule) -> Evaluation:
    """Sweep ``schedule`` over ``problem`` event by event and return exact completion times.

    Parameters
    ----------
    problem
        A :class:`tavc_sched.model.Problem` (anything with ``m``, ``n``, ``jobs``,
        ``machines`` and ``time(i, j, alloc)``), or the path of a model file.
    schedule
        A :class:`Schedule`: per machine the job order and optional waits; it must name
        every job exactly once.

    Returns
    -------
    Evaluation

    Raises
    ------
    TypeError
        If ``problem`` or ``schedule`` is of the wrong type (a list of lists is not a
        schedule: wrap it in :class:`Schedule`).
    ModelError
        If the schedule does not fit the problem, or it deadlocks (a job waits for a job
        that can never complete, e.g. circular waits).

    Examples
    --------
    Two jobs that slow each other down while both run (a count-based interaction):

    >>> from types import SimpleNamespace as NS
    >>> t = {1: 1.0, 2: 4.0}   # time of a unit job with 1 or 2 busy machines
    >>> prob = NS(m=2, n=2, machines=[NS(name="M1"), NS(name="M2")],
    ...           jobs=[NS(name="a", weight=1.0), NS(name="b", weight=1.0)],
    ...           time=lambda i, j, A: t[sum(x is not None for x in A)])
    >>> ev = evaluate(prob, Schedule([[0], [1]]))
    >>> ev.completion.tolist(), ev.objective
    ([4.0, 4.0], 8.0)
    >>> from tavc_sched.scheduling.schedule import Step
    >>> ev = evaluate(prob, Schedule([[0], [Step(1, after=(0,))]]))   # M2 idles until a completes
    >>> ev.completion.tolist(), [s.allocation for s in ev.slices]
    ([1.0, 2.0], [(0, None), (None, 1)])
    """
    from tavc_sched.model.io import as_problem

    problem = as_problem(problem, duck=("m", "n", "jobs", "machines", "time"))
    if not isinstance(schedule, Schedule):
        raise TypeError(
            f"schedule must be a Schedule, got {type(schedule).__name__} {schedule!r}; build one "
            "with Schedule([[0, 1], [2]]) (job indices per machine) or read a schedule file "
            "with tavc_sched.cli.scheduling.load_schedule(problem, path)")
    validate_schedule(problem, schedule)
    m, n = problem.m, problem.n
    seqs = schedule.sequences
    weights = np.array([float(job.weight) for job in problem.jobs])
    pos = [0] * m
    running: list[int | None] = [None] * m
    remaining = [0.0] * m
    start = np.full(n, np.nan)
    completion = np.full(n, np.nan)
    machine = np.full(n, -1, dtype=int)
    slices: list[Slice] = []
    t = 0.0
    while True:
        for j in range(m):
            if running[j] is None and pos[j] < len(seqs[j]):
                step = seqs[j][pos[j]]
                # Event times are produced by this sweep itself (a not_before or a
                # completion becomes `t` exactly), so exact comparisons are safe here.
                if step.not_before <= t and all(completion[a] <= t for a in step.after):
                    running[j] = step.job
                    remaining[j] = 1.0
                    start[step.job] = t
                    machine[step.job] = j
        alloc = tuple(running)
        if all(r is None for r in running) and all(pos[j] == len(seqs[j]) for j in range(m)):
            break
        finish = _finish_times(problem, alloc, remaining, t)
        waits = [
            seqs[j][pos[j]].not_before
            for j in range(m)
            if running[j] is None and pos[j] < len(seqs[j]) and seqs[j][pos[j]].not_before > t
        ]
        t_next = min([*finish, *waits])
        if math.isinf(t_next):
            raise _deadlock(problem, seqs, pos, running, t)
        if slices and slices[-1].allocation == alloc:
            slices[-1] = Slice(slices[-1].t0, t_next, alloc)
        else:
            slices.append(Slice(t, t_next, alloc))
        tol = _SIMULTANEOUS * max(1.0, abs(t_next))
        for j, i in enumerate(running):
            if i is None:
                continue
            if finish[j] - t_next <= tol:
                completion[i] = t_next
                running[j] = None
                pos[j] += 1
            else:
                remaining[j] *= (finish[j] - t_next) / (finish[j] - t)
        t = t_next
    objective = float(weights @ completion) if n else 0.0
    makespan = float(completion.max()) if n else 0.0
    return Evaluation(
        problem=problem,
        schedule=schedule,
        start=start,
        completion=completion,
        machine=machine,
        objective=objective,
        makespan=makespan,
        slices=tuple(slices),
    )
