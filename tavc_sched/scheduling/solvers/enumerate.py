"""Exact P/Q/R||ΣwC by enumerating job-to-machine assignments, WSPT on every machine.

Once the jobs of a machine are fixed, Smith's rule sequences them optimally, so the
optimum is the best of the ``m^n`` assignments. For a fixed machine ``j`` order jobs by
``p_ij / w_i``; two jobs ``a`` before ``b`` on ``j`` cost ``w_b p_aj`` extra (``b`` waits for
``a``), so an assignment ``x`` costs

    Σ_i w_i p_{i x_i}  +  Σ_{a<b, x_a = x_b}  pair[x_a, a, b],

a quadratic form in the assignment. The search is a depth-first branch and bound over the
first jobs with the bound "cost of the assigned jobs + for each unassigned job, its
cheapest insertion into the current partial assignment" (insertion costs only grow as
machines fill up, so the bound is valid), or, if larger, "cost of the assigned jobs +
each unassigned job's cheapest delay caused by assigned jobs + the Eastman-Even-Isaacs
bound on the unassigned jobs among themselves", and the last few jobs of every branch are
enumerated at once with numpy. A child keeps its parent's bound when its own is lower
(its assignments are a subset of the parent's), so bounds never decrease down the tree
and the least open bound, which progress reports and a stopped search returns, never
decreases either. Identical machines (equal columns of ``p``) are interchangeable: a job
opens at most one of several still-empty identical machines.
"""

from __future__ import annotations

import itertools
import math
from functools import lru_cache
from typing import Any

import numpy as np

from tavc_sched._errors import TooLargeError
from tavc_sched.scheduling.solvers._common import (
    CLASSICAL_CLASS,
    Limits,
    ProgressCallback,
    classical_data,
    identical_machine_groups,
    schedule_from_assignment,
    sequence_cost,
    wspt_order,
)
from tavc_sched.scheduling.solvers.result import Result

__all__ = [
    "solve_enumerate",
    "pair_costs",
    "assignment_costs",
    "greedy_assignment",
    "eei_bound",
    "DEFAULT_MAX_ASSIGNMENTS",
]

#: Without a time or node limit, refuse instances with more assignments than this. Pruning
#: usually examines a tiny fraction of them (4 x 20 random unrelated instances: < 1e6
#: nodes), but nearly identical machines can defeat it, and the worst case is what counts.
DEFAULT_MAX_ASSIGNMENTS = 10**9

#: Complete this many assignments at once in numpy (last jobs of a branch).
_BLOCK = 4096


def pair_costs(p: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``pair[j, a, b]``: extra cost when jobs a and b share machine j (WSPT order).

    Examples
    --------
    >>> pc = pair_costs(np.array([[1.0], [2.0]]), np.array([1.0, 1.0]))
    >>> pc[0].tolist()   # job 0 goes first (shorter); job 1 waits 1 unit
    [[0.0, 1.0], [1.0, 0.0]]
    """
    n, m = p.shape
    pc = np.zeros((m, n, n))
    for j in range(m):
        rank = np.empty(n, dtype=int)
        rank[wspt_order(p[:, j], w)] = np.arange(n)
        before = rank[:, None] < rank[None, :]  # before[a, b]: a precedes b on j
        pc[j] = np.where(before, w[None, :] * p[:, j][:, None], w[:, None] * p[:, j][None, :])
        np.fill_diagonal(pc[j], 0.0)
    return pc


def assignment_costs(p: np.ndarray, w: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``Σ w C`` of each row of ``x`` (assignments, N x n machine indices), WSPT on each machine.

    Examples
    --------
    >>> p = np.array([[1.0, 1.0], [2.0, 2.0]]); w = np.ones(2)
    >>> assignment_costs(p, w, np.array([[0, 0], [0, 1]])).tolist()   # C = (1, 3) or (1, 2)
    [4.0, 3.0]
    """
    x = np.atleast_2d(x)
    n = p.shape[0]
    pc = pair_costs(p, w)
    total = (w[None, :] * p[np.arange(n)[None, :], x]).sum(axis=1)
    for a, b in itertools.combinations(range(n), 2):
        total += np.where(x[:, a] == x[:, b], pc[x[:, a], a, b], 0.0)
    return total


def eei_bound(p: np.ndarray, w: np.ndarray, m: int) -> float:
    """Eastman-Even-Isaacs (1964) lower bound on P||ΣwC: ``Z_1 / m + (m-1)/(2m) Σ w p``.

    ``Z_1`` is the single-machine WSPT optimum; the bound holds for any schedule of the jobs
    on m identical machines, hence (with ``p_i = min_j p_ij``) on unrelated ones.

    Examples
    --------
    >>> eei_bound(np.array([1.0, 1.0]), np.ones(2), 2)   # Z_1 = 3: 3/2 + 1/4 * 2 = 2 = OPT
    2.0
    """
    if len(p) == 0:
        return 0.0
    order = wspt_order(p, w)
    z1 = sequence_cost(p[order], w[order])
    return z1 / m + (m - 1) / (2 * m) * float(w @ p)


def greedy_assignment(
    p: np.ndarray, w: np.ndarray, pc: np.ndarray | None = None, order: np.ndarray | None = None
) -> np.ndarray:
    """Place jobs one by one (heaviest ``w * min p`` first) where their insertion is cheapest.

    Examples
    --------
    >>> greedy_assignment(np.array([[1.0, 3.0], [1.0, 3.0]]), np.ones(2)).tolist()
    [0, 0]
    """
    pc = pair_costs(p, w) if pc is None else pc
    order = np.argsort(-(w * p.min(axis=1)), kind="stable") if order is None else order
    ins = w[:, None] * p
    assign = np.empty(len(p), dtype=int)
    for i in order:
        j = int(np.argmin(ins[i]))
        assign[i] = j
        ins[:, j] += pc[j, :, i]
    return assign


@lru_cache(maxsize=16)
def _all_assignments(m: int, r: int) -> np.ndarray:
    """Every assignment of r jobs to m machines, as an (m^r, r) array."""
    grids = np.indices((m,) * r).reshape(r, -1).T
    return np.ascontiguousarray(grids)


def solve_enumerate(
    problem: Any,
    *,
    time_limit: float | None = None,
    node_limit: int | None = None,
    progress: ProgressCallback | None = None,
    max_assignments: int = DEFAULT_MAX_ASSIGNMENTS,
) -> Result:
    """Solve classical P/Q/R||ΣwC exactly by pruned enumeration of assignments.

    Parameters
    ----------
    problem
        A classical problem (``problem.is_classical``).
    time_limit, node_limit
        Budgets; when one is hit the result has status ``time_limit`` / ``node_limit``
        with the best schedule found and a valid lower bound.
    progress
        Called with a ``Progress`` (incumbent, least open bound) after 2 s, then once a
        second; a ``KeyboardInterrupt`` from it stops the search (``interrupted``).
    max_assignments
        Without any limit, refuse (``TooLargeError``) when ``m^n`` exceeds this.

    Notes
    -----
    ``nodes`` counts partial assignments expanded plus complete assignments evaluated.

    Examples
    --------
    >>> from tavc_sched.scheduling.reductions import unrelated_problem
    >>> # J1 (w 2) is fast on M1, J2 on M2: apart they finish at 1 and 1 -> 2*1 + 1*1.
    >>> r = solve_enumerate(unrelated_problem([[1.0, 5.0], [5.0, 1.0]], [2.0, 1.0]))
    >>> r.objective, r.status
    (3.0, 'optimal')
    """
    limits = Limits(time_limit, node_limit, progress=progress, solver="enumerate")
    p, w = classical_data(problem, "enumerate")
    n, m = p.shape
    size = m**n
    if size > max_assignments and limits.unlimited:
        raise TooLargeError(
            f"enumeration would examine up to m^n = {m}^{n} = {float(size):.3g} assignments "
            f"(limit {float(max_assignments):.3g}); use solver 'milp' or give a time or node limit"
        )
    assign, bound, nodes = _search(p, w, limits)
    schedule, cost = schedule_from_assignment(p, w, assign)
    status = limits.hit or "optimal"
    if status == "optimal":
        bound = cost
    return Result(
        cost,
        status,
        min(bound, cost),
        schedule,
        "enumerate",
        nodes,
        limits.elapsed(),
        CLASSICAL_CLASS,
    )


def _search(p: np.ndarray, w: np.ndarray, limits: Limits) -> tuple[np.ndarray, float, int]:
    """Depth-first branch and bound; returns (assignment, lower bound, nodes)."""
    n, m = p.shape
    if n == 0:
        return np.zeros(0, dtype=int), 0.0, 0
    pc = pair_costs(p, w)
    group = identical_machine_groups(p)
    # Heavy, long jobs first: their placement moves the bound most.
    perm = np.argsort(-(w * p.min(axis=1)), kind="stable")
    r_block = max(1, min(n, int(math.log(_BLOCK) / math.log(max(m, 2)))))
    depth_leaf = n - r_block
    block_jobs = perm[depth_leaf:]
    block_x = _all_assignments(m, r_block)
    block_pairs = list(itertools.combinations(range(r_block), 2))
    base = w[:, None] * p

    # The jobs still unassigned at depth d are always perm[d:], so the Eastman-Even-Isaacs
    # bound on their own P||ΣwC cost (times min_j p_ij) is computed once per depth.
    pmin = p.min(axis=1)
    eei_suffix = [eei_bound(pmin[perm[d:]], w[perm[d:]], m) for d in range(n + 1)]
    greedy = greedy_assignment(p, w, pc, perm)
    best_assign = greedy
    best = float(assignment_costs(p, w, greedy[None, :])[0])

    nodes = 0
    # Stack entries: (depth, assignment so far, insertion costs, cost so far, lower bound).
    # The root's bound is the same rule with nothing assigned: the larger of every job at
    # its fastest and the Eastman-Even-Isaacs bound on all jobs.
    root_lb = max(float(base.min(axis=1).sum()), eei_suffix[0])
    root = (0, np.full(n, -1, dtype=int), base.copy(), 0.0, root_lb)
    stack = [root]
    while stack:
        # The least bound on the stack (or the incumbent) is valid at any time.
        limits.report(nodes, lambda b=best: (b, min(b, min(e[4] for e in stack))))
        if limits.exceeded(nodes):
            open_bound = min(entry[4] for entry in stack)
            return best_assign, min(best, open_bound), nodes
        d, assign, ins, cost, lb = stack.pop()
        if lb >= best - 1e-9 * max(1.0, best):
            continue
        nodes += 1
        if d == depth_leaf:
            # Complete all block jobs at once: their insertions into the prefix plus the
            # pair costs among themselves.
            total = cost + ins[block_jobs[None, :], block_x].sum(axis=1)
            for a, b in block_pairs:
                xa, xb = block_x[:, a], block_x[:, b]
                total += np.where(xa == xb, pc[xa, block_jobs[a], block_jobs[b]], 0.0)
            nodes += len(total)
            k = int(np.argmin(total))
            if total[k] < best - 1e-12 * max(1.0, best):
                best = float(total[k])
                best_assign = assign.copy()
                best_assign[block_jobs] = block_x[k]
            continue
        i = perm[d]
        used = np.zeros(m, dtype=bool)
        used[assign[assign >= 0]] = True
        rest = perm[d + 1 :]
        children = []
        for j in range(m):
            if not used[j] and any(group[k] == group[j] and not used[k] for k in range(j)):
                continue  # an earlier identical machine is also empty: the same subtree
            c_cost = cost + ins[i, j]
            c_ins = ins.copy()
            c_ins[:, j] += pc[j, :, i]
            c_lb = c_cost
            if len(rest):
                rest_ins = c_ins[rest]
                c_lb += max(
                    float(rest_ins.min(axis=1).sum()),
                    float((rest_ins - base[rest]).min(axis=1).sum()) + eei_suffix[d + 1],
                )
            c_lb = max(c_lb, lb)
            if c_lb < best - 1e-9 * max(1.0, best):
                c_assign = assign.copy()
                c_assign[i] = j
                children.append((c_lb, d + 1, c_assign, c_ins, c_cost))
        # Cheapest bound last on the stack, so it is explored first.
        for c_lb, c_d, c_assign, c_ins, c_cost in sorted(children, key=lambda c: -c[0]):
            stack.append((c_d, c_assign, c_ins, c_cost, c_lb))
    return best_assign, best, nodes
