"""Exact branch and bound for interaction-dependent problems (R_ID|sc|ΣwC and beyond).

Schedule class. Non-preemptive schedules in which every job starts at time 0 or at the
completion time of some job. At every such *decision epoch* each free machine either
starts an unscheduled job or stays idle until the next completion (and then decides
again), so deliberate idling is searched. Under the rate reading a job's speed depends on
what runs beside it; starting a job strictly between two completions can in principle
pay, and such schedules are *not* searched: the optimum is over the class above. For
classical problems the class contains a WSPT schedule, so it is then the true optimum.

Search. Depth first over epochs; between epochs the state is advanced exactly as
:func:`~tavc_sched.scheduling.semantics.evaluate` does (rates ``1 / g(A)``, piecewise
constant). Pruning:

* a lower bound valid under interaction: ``q_i`` = the smallest time job ``i`` can take
  under any allocation (``g`` minimised over machines and allocations). Under the rate
  reading job ``i`` then occupies a machine for at least ``q_i``, so the rest of the
  schedule costs at least what ``P||ΣwC`` with times ``q`` costs from time ``t``: we use the
  larger of ``Σ w_i (t + q_i)`` and the Eastman-Even-Isaacs (1964) bound
  ``t Σw + Z_1 / m + (m - 1) / (2m) Σ w_i q_i`` (``Z_1``: WSPT on one machine). Running
  jobs add ``w (t + remaining * q_ij)`` on their machine. A node's bound is also at least
  its parent's (a subtree's optimum is at least its parent's), so a node keeps the larger
  of the two: bounds never decrease down the tree.
* dominance: two nodes with the same unfinished jobs and the same running jobs (with the
  same remaining work) have the same future, shifted in time; since ``g`` does not depend on
  the clock, the one with the smaller ``cost + t * (weight still unfinished)`` dominates.
* symmetry: interchangeable jobs (same class, work and weight for class-based
  interactions; same row of ``p`` for classical ones) and interchangeable machines
  (count-based or identical columns) are branched on once.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from tavc_sched._errors import TavcError, TooLargeError
from tavc_sched.model.interaction import class_counts
from tavc_sched.scheduling.reductions import OwnMachineTime
from tavc_sched.scheduling.schedule import Schedule, Step
from tavc_sched.scheduling.semantics import _SIMULTANEOUS  # the same ties as evaluate()
from tavc_sched.scheduling.solvers._common import (
    Limits,
    ProgressCallback,
    identical_machine_groups,
)
from tavc_sched.scheduling.solvers.result import Result

__all__ = ["solve_bnb", "BNB_CLASS", "search_size", "min_times", "DEFAULT_MAX_SIZE"]

BNB_CLASS = (
    "non-preemptive schedules in which every job starts at time 0 or at the completion time "
    "of another job, a machine being allowed to stay idle until any later completion; with "
    "interaction, schedules that start jobs strictly between completions are not searched"
)

#: Without a time or node limit, refuse problems whose :func:`search_size` exceeds this.
DEFAULT_MAX_SIZE = 10**11

_CLASS_BASED = ("count", "machine_count", "table", "composition")
_KEY_DIGITS = 9  # remaining work is rounded to this many digits in dominance keys


def search_size(n: int, m: int) -> int:
    """Rough size of the schedule class: ordered assignments times an idle choice per job.

    ``n! * C(n + m - 1, m - 1)`` ways to give each machine an ordered list of jobs, times
    ``2^n`` for "start at once or wait". Used only to refuse hopeless problems up front.

    Examples
    --------
    >>> search_size(8, 3)
    464486400
    """
    return math.factorial(n) * math.comb(n + m - 1, m - 1) * 2**n


def _fixed_times(problem: Any) -> np.ndarray | None:
    """``p[i, j]`` when a job's time on a machine does not depend on the other jobs:
    classical kinds and Theorem 1's reduction (:class:`OwnMachineTime`); else ``None``."""
    if problem.is_classical:
        return np.asarray(problem.processing_matrix(), dtype=float).reshape(problem.n, problem.m)
    fn = getattr(problem.interaction, "fn", None)
    if isinstance(fn, OwnMachineTime):
        return np.asarray(fn.p, dtype=float)
    return None


def min_times(problem: Any, max_evaluations: int = 2_000_000) -> np.ndarray:
    """``q[i, j]``: the least time job i can take on machine j under any allocation.

    Classical kinds and Theorem 1's reduction: ``p_ij``. Class-based kinds (count, machine_count, table,
    composition): ``work_i`` times the least class time over every class-allocation the
    job set can realise. Other kinds (``function``): minimum over every job-allocation,
    or 0 (a valid but weak bound) if there are more than ``max_evaluations`` of them.
    Allocations the model leaves undefined are skipped.

    Examples
    --------
    >>> from tavc_sched.model import load_problem, model_path
    >>> min_times(load_problem(model_path("teaching/interference.toml"))).tolist()
    [[2.0, 2.0], [4.0, 4.0], [1.0, 1.0], [1.0, 1.0]]
    """
    n, m = problem.n, problem.m
    fixed = _fixed_times(problem)
    if fixed is not None:
        return fixed
    kind = problem.interaction.kind
    q = np.full((n, m), math.inf)
    if kind in _CLASS_BASED:
        per_class = [sum(1 for job in problem.jobs if job.cls == k) for k in range(problem.K)]
        if (problem.K + 1) ** (m - 1) * problem.K * m <= max_evaluations:
            best = np.full((problem.K, m), math.inf)
            for k in range(problem.K):
                if not per_class[k]:
                    continue
                need = np.array(per_class)
                need[k] -= 1  # the job itself occupies machine j
                for others in itertools.product([None, *range(problem.K)], repeat=m - 1):
                    if np.any(class_counts(others, problem.K) > need):
                        continue  # more machines on a class than it has jobs left
                    for j in range(m):
                        calloc = (*others[:j], k, *others[j:])
                        try:
                            best[k, j] = min(
                                best[k, j], problem.interaction.class_time(problem, k, j, calloc)
                            )
                        except TavcError:
                            continue  # the model defines no time for this allocation
            for i, job in enumerate(problem.jobs):
                q[i] = job.work * best[job.cls]
            return np.where(np.isfinite(q), q, 0.0)
    count = n * m * sum(math.perm(n - 1, r) * math.comb(m - 1, r) for r in range(min(n, m)))
    if count > max_evaluations:
        return np.zeros((n, m))
    for i in range(n):
        others_jobs = [x for x in range(n) if x != i]
        for j in range(m):
            for r in range(min(n - 1, m - 1) + 1):
                for slots in itertools.combinations([x for x in range(m) if x != j], r):
                    for chosen in itertools.permutations(others_jobs, r):
                        alloc: list[int | None] = [None] * m
                        alloc[j] = i
                        for s, c in zip(slots, chosen, strict=True):
                            alloc[s] = c
                        try:
                            q[i, j] = min(q[i, j], problem.time(i, j, tuple(alloc)))
                        except TavcError:
                            continue
    return np.where(np.isfinite(q), q, 0.0)


def _job_groups(problem: Any) -> list[int]:
    """Per job, the index of the first interchangeable job."""
    p = _fixed_times(problem)
    if p is not None:
        keys = [(tuple(p[i]), job.weight) for i, job in enumerate(problem.jobs)]
    elif problem.interaction.kind in _CLASS_BASED:
        keys = [(job.cls, job.work, job.weight) for job in problem.jobs]
    else:
        return list(range(problem.n))
    first: dict[Any, int] = {}
    return [first.setdefault(key, i) for i, key in enumerate(keys)]


def _machine_groups(problem: Any) -> list[int]:
    """Per machine, the index of the first interchangeable machine."""
    p = _fixed_times(problem)
    if p is not None:
        return identical_machine_groups(p)
    if problem.is_homogeneous_sc:
        return [0] * problem.m
    return list(range(problem.m))


def solve_bnb(
    problem: Any,
    *,
    time_limit: float | None = None,
    node_limit: int | None = None,
    progress: ProgressCallback | None = None,
    max_size: int = DEFAULT_MAX_SIZE,
) -> Result:
    """Branch and bound over schedules whose starts are 0 or completion times.

    Works for every interaction kind (classical ones included, for cross-checks).
    ``nodes`` counts decision epochs reached. See the module docstring for the bound,
    dominance and symmetry rules; :data:`BNB_CLASS` is the schedule class. ``progress``
    is called after 2 s and then once a second with the incumbent and the best valid
    bound known at that moment (the least bound of the subtrees not yet explored); a
    ``KeyboardInterrupt`` from it stops the search with status ``interrupted``. The
    final ``best_bound`` is the same quantity when the search stops, so it is never
    below a bound a progress line printed.

    Examples
    --------
    Two identical robots on one class whose jobs slow each other fourfold (a unit of work
    takes 1 alone, 4 with two robots on the class). Starting both jobs at once finishes
    both at 4 (10*4 + 1*4 = 44); running H first and L after it costs 10*1 + 1*2 = 12,
    which leaves a machine idle while L waits:

    >>> from tavc_sched.model import CountBased, Job, Machine, Problem, TaskClass
    >>> prob = Problem(machines=(Machine("r1"), Machine("r2")), classes=(TaskClass("A"),),
    ...                jobs=(Job("H", weight=10.0), Job("L", weight=1.0)),
    ...                interaction=CountBased(np.array([[1.0, 4.0]])))
    >>> r = solve_bnb(prob)
    >>> r.objective, r.status
    (12.0, 'optimal')
    """
    limits = Limits(time_limit, node_limit, progress=progress, solver="bnb")
    n, m = problem.n, problem.m
    size = search_size(n, m)
    if size > max_size and limits.unlimited:
        raise TooLargeError(
            f"branch and bound over {n} jobs and {m} machines: the schedule class has roughly "
            f"n! C(n+m-1, m-1) 2^n = {float(size):.3g} schedules (limit {float(max_size):.3g}); "
            "give a time or node limit"
        )
    search = _Search(problem, limits)
    search.run()
    status = limits.hit or ("optimal" if search.best_path is not None else "infeasible")
    if search.best_path is None:
        return Result(
            math.inf,
            status,
            search.bound(),
            None,
            "bnb",
            search.nodes,
            limits.elapsed(),
            BNB_CLASS,
        )
    schedule = search.schedule()
    best = search.best
    bound = best if status == "optimal" else min(best, search.bound())
    return Result(best, status, bound, schedule, "bnb", search.nodes, limits.elapsed(), BNB_CLASS)


class _Search:
    """State and recursion of one branch and bound run."""

    def __init__(self, problem: Any, limits: Limits) -> None:
        self.problem = problem
        self.limits = limits
        self.n, self.m = problem.n, problem.m
        self.w = problem.weights
        self.wl = [float(x) for x in self.w]  # Python floats: faster scalars, plain results
        self.q = min_times(problem)
        self.q_job = self.q.min(axis=1) if self.n else np.zeros(0)
        self.ql = self.q.tolist()
        self.qjl = [float(x) for x in self.q_job]
        self.order_q = (
            [int(i) for i in np.lexsort((np.arange(self.n), self.q_job / self.w))] if self.n else []
        )
        self.job_group = _job_groups(problem)
        self.machine_group = _machine_groups(problem)
        self.times_cache: dict[tuple, tuple[float, ...] | None] = {}
        self.seen: dict[tuple, float] = {}
        self.best = math.inf
        # Path entries: (job, machine, start, jobs whose completion defines the start).
        self.best_path: list[tuple[int, int, float, tuple[int, ...]]] | None = None
        self.nodes = 0
        self.open_bounds: list[float] = []  # bounds of subtrees left unexplored by a limit
        self.stopped = False
        self.root_bound = 0.0
        # Per depth of the recursion: the children of that node (bound first) and the
        # index of the one being explored, so progress can report the least open bound.
        self.levels: list[tuple[list, list[int]]] = []

    # ------------------------------------------------------------ model access
    def times(self, alloc: tuple[int | None, ...]) -> tuple[float, ...] | None:
        """Per machine ``g`` under ``alloc`` (0 for idle), or None if the model leaves it undefined."""
        hit = self.times_cache.get(alloc)
        if hit is not None or alloc in self.times_cache:
            return hit
        try:
            out = tuple(
                0.0 if i is None else float(self.problem.time(i, j, alloc))
                for j, i in enumerate(alloc)
            )
        except TavcError:
            out = None
        if out is not None and any(
            i is not None and not g > 0 for g, i in zip(out, alloc, strict=True)
        ):
            out = None
        self.times_cache[alloc] = out
        return out

    # ------------------------------------------------------------ bounds
    def lower_bound(self, t: float, cost: float, running: tuple, unscheduled: int) -> float:
        """Cost so far + running jobs at their fastest + the P||ΣwC bound on the rest.

        Plain Python over precomputed lists: it runs for every child, on a handful of jobs,
        where numpy's per-call overhead dominated the search.
        """
        lb = cost
        w, q = self.wl, self.ql
        for j, slot in enumerate(running):
            if slot is not None:
                i, rem = slot
                lb += w[i] * (t + rem * q[i][j])
        if unscheduled:
            qj = self.qjl
            total_w = sum_wq = z1 = elapsed = 0.0
            for i in self.order_q:  # Smith's order of (q, w): Z_1 in one pass
                if unscheduled >> i & 1:
                    elapsed += qj[i]
                    z1 += w[i] * elapsed
                    total_w += w[i]
                    sum_wq += w[i] * qj[i]
            m = self.m
            lb += t * total_w + max(sum_wq, z1 / m + (m - 1) / (2 * m) * sum_wq)
        return lb

    def bound(self) -> float:
        """A valid lower bound on the optimum over the class, from what is known so far.

        Every subtree is explored, pruned against the incumbent, or open with a bound
        that is at least the root bound (bounds are passed down the tree), so the least of
        the incumbent and the open bounds is valid and never below the root bound.
        """
        found = [self.best] if self.best_path is not None else []
        candidates = [*self.open_bounds, *found]
        if candidates:
            return min(candidates)
        return math.inf if not self.stopped else self.root_bound

    def progress_state(self) -> tuple[float, float]:
        """(incumbent, bound) for progress reports while the search runs.

        It is called at the deepest depth just before a child is entered. The open
        subtrees are that child, its siblings after it, and at every shallower depth the
        siblings after the child being explored (which the deeper depths stand for);
        children are sorted by bound, so the first one left at each depth has the least.
        The least of these and the incumbent is valid, and it is what :meth:`bound`
        returns if the search stops now.
        """
        open_min = math.inf
        last = len(self.levels) - 1
        for depth, (children, pos) in enumerate(self.levels):
            first_open = pos[0] if depth == last else pos[0] + 1
            if first_open < len(children):
                open_min = min(open_min, children[first_open][0])
        return self.best, min(self.best, open_min)

    # ------------------------------------------------------------ search
    def run(self) -> None:
        if self.n == 0:
            self.best, self.best_path = 0.0, []
            return
        all_jobs = (1 << self.n) - 1
        self.path: list[tuple[int, int, float, tuple[int, ...]]] = []
        self.root_bound = self.lower_bound(0.0, 0.0, (None,) * self.m, all_jobs)
        self.epoch(0.0, 0.0, (None,) * self.m, all_jobs, (), float(self.w.sum()), self.root_bound)

    def key(self, running: tuple, unscheduled: int) -> tuple:
        groups = self.job_group
        pending = tuple(sorted(groups[i] for i in range(self.n) if unscheduled >> i & 1))
        slots: dict[int, list] = {}
        for j, slot in enumerate(running):
            entry = None if slot is None else (groups[slot[0]], round(slot[1], _KEY_DIGITS))
            slots.setdefault(self.machine_group[j], []).append(entry)
        canon = tuple(
            (g, tuple(sorted(v, key=lambda e: (e is None, e or (0, 0.0)))))
            for g, v in sorted(slots.items())
        )
        return pending, canon

    def epoch(
        self,
        t: float,
        cost: float,
        running: tuple,
        unscheduled: int,
        trigger: tuple[int, ...],
        w_left: float,
        floor: float,
    ) -> None:
        """Decide what the free machines do at time ``t``, then recurse on each choice.

        ``floor`` is this node's bound; children inherit it when their own is lower.
        """
        if not unscheduled and all(s is None for s in running):
            if cost < self.best - 1e-12 * max(1.0, abs(cost)):
                self.best, self.best_path = cost, list(self.path)
            return
        free = [j for j in range(self.m) if running[j] is None]
        pending = [i for i in range(self.n) if unscheduled >> i & 1]
        children = []
        for choice in self.joint_choices(free, pending):
            child = self.advance(t, cost, running, unscheduled, choice, w_left)
            if child is not None:
                children.append((max(child[0], floor), choice, child))
        children.sort(key=lambda c: c[0])
        pos = [-1]
        self.levels.append((children, pos))
        for lb, choice, (_, t2, cost2, running2, unsched2, done, w2) in children:
            pos[0] += 1
            if self.stopped:
                self.open_bounds.append(lb)
                continue
            if lb >= self.best - 1e-9 * max(1.0, abs(self.best)):
                continue
            key = self.key(running2, unsched2)
            value = cost2 + t2 * w2
            old = self.seen.get(key)
            if old is not None and old <= value + 1e-9 * max(1.0, abs(value)):
                continue
            self.seen[key] = value
            self.nodes += 1
            check = self.limits.node_limit is not None or self.nodes % 256 == 0
            if check:
                self.limits.report(self.nodes, self.progress_state)
            if check and self.limits.exceeded(self.nodes):
                self.stopped = True
                self.open_bounds.append(lb)
                continue
            mark = len(self.path)
            for j, i in choice:
                self.path.append((i, j, t, trigger))
            self.epoch(t2, cost2, running2, unsched2, done, w2, lb)
            del self.path[mark:]
        self.levels.pop()

    def joint_choices(self, free: list[int], pending: list[int]):
        """Every assignment of free machines to distinct pending jobs or to idle, up to symmetry."""
        groups, mgroup = self.job_group, self.machine_group

        def rec(pos: int, taken: frozenset, last_option: dict[int, float]):
            if pos == len(free):
                yield ()
                return
            j = free[pos]
            floor = last_option.get(mgroup[j], -1.0)
            seen_groups: set[int] = set()
            for i in pending:
                g = groups[i]
                if i in taken or g in seen_groups:
                    continue
                seen_groups.add(g)  # only the first free job of an interchangeable group
                if g < floor:
                    continue  # identical free machines take options in non-decreasing order
                for rest in rec(pos + 1, taken | {i}, {**last_option, mgroup[j]: g}):
                    yield ((j, i), *rest)
            for rest in rec(pos + 1, taken, {**last_option, mgroup[j]: math.inf}):
                yield rest

        yield from rec(0, frozenset(), {})

    def advance(self, t, cost, running, unscheduled, choice, w_left):
        """Start ``choice`` at ``t`` and run to the next completion; return the child or None."""
        run = list(running)
        unsched = unscheduled
        for j, i in choice:
            run[j] = (i, 1.0)
            unsched &= ~(1 << i)
        if all(s is None for s in run):
            return None  # nothing would ever happen again
        alloc = tuple(None if s is None else s[0] for s in run)
        g = self.times(alloc)
        if g is None:
            return None
        finish = [math.inf if s is None else t + s[1] * g[j] for j, s in enumerate(run)]
        t2 = min(finish)
        tol = _SIMULTANEOUS * max(1.0, abs(t2))
        done: list[int] = []
        for j, s in enumerate(run):
            if s is None:
                continue
            if finish[j] - t2 <= tol:
                i = s[0]
                cost += self.wl[i] * t2
                w_left -= self.wl[i]
                done.append(i)
                run[j] = None
            else:
                run[j] = (s[0], s[1] * (finish[j] - t2) / (finish[j] - t))
        running2 = tuple(run)
        lb = self.lower_bound(t2, cost, running2, unsched)
        return lb, t2, cost, running2, unsched, tuple(done), w_left

    # ------------------------------------------------------------ result
    def schedule(self) -> Schedule:
        """The best path as a :class:`Schedule` whose waits reproduce its start times."""
        seqs: list[list[Step]] = [[] for _ in range(self.m)]
        for i, j, _start, trigger in sorted(self.best_path or [], key=lambda e: e[2]):
            prev = seqs[j][-1].job if seqs[j] else None
            # A job that does not start when its predecessor completes follows an idle wait:
            # "wait for the completion of the job that ended then" reproduces it exactly,
            # without comparing floating-point times.
            if not trigger or prev in trigger:
                seqs[j].append(Step(i))
            else:
                seqs[j].append(Step(i, after=(min(trigger),)))
        return Schedule(seqs)
