"""Exact R||ΣwC by branch and price over single-machine WSPT schedules.

Master (set partitioning). A column ``s`` is a set of jobs on one machine ``j`` processed
in Smith's order for ``j`` without idling, at cost ``c_s = Σ_{i ∈ s} w_i C_i``. With
``λ_s ≥ 0``::

    min Σ c_s λ_s   s.t.   Σ_{s ∋ i} λ_s = 1  (each job i, dual π_i),
                           Σ_{s on j} λ_s ≤ 1  (each machine j, dual σ_j ≤ 0).

Every optimal schedule of the classical problem is one column per machine (no idling,
WSPT on each machine; ``CLASSICAL_CLASS``), so the integer master is exact over all
schedules. Columns are priced by a time-indexed DP per machine
(:mod:`.pricing`; van den Akker, Hoogeveen & van de Velde 1999; Chen & Powell 1999) and
the LP is solved by HiGHS (``highspy``), warm-started as columns are added.

Bounds. For any job duals ``π`` the Lagrangian bound ``Σ π_i + Σ_j min(0, F_j(π))``
(``F_j``: the pricing minimum on machine j, the empty column costing 0) is a valid lower
bound, since each machine takes at most one column. It is the only bound used, so a
column generation stopped early (limits, tailing off) still gives a valid bound. Duals
are smoothed (Wentges 1997): pricing at ``α π_best + (1 - α) π_LP`` with ``π_best`` the
duals of the best bound so far, falling back to ``π_LP`` when that finds no column. With
integer times and weights the optimum is an integer, so bounds are rounded up.

Branching. On ``x_ij = Σ_{s on j, s ∋ i} λ_s`` (job i on machine j), the most fractional
one: ``x_ij = 1`` forbids job i on every other machine, ``x_ij = 0`` forbids it on j. Both
only remove jobs from a machine's DP, so pricing stays the same DP. Nodes are explored
best bound first. Upper bounds: greedy insertion plus move/swap local search at every
node (respecting its branching decisions), and the rounded LP solution.
"""

from __future__ import annotations

import heapq
import math
from typing import Any

import numpy as np

from tavc_sched._errors import ModelError, SolverError, TooLargeError
from tavc_sched.scheduling.solvers._common import (
    CLASSICAL_CLASS,
    Limits,
    ProgressCallback,
    classical_data,
    quiet_stdout,
    schedule_from_assignment,
    wspt_order,
)
from tavc_sched.scheduling.solvers.branch_price.heuristic import greedy_restricted, local_search
from tavc_sched.scheduling.solvers.branch_price.pricing import price
from tavc_sched.scheduling.solvers.branch_price.sizes import DEFAULT_MAX_CELLS, dp_cells, time_scale
from tavc_sched.scheduling.solvers.enumerate import assignment_costs, pair_costs
from tavc_sched.scheduling.solvers.result import Result

__all__ = ["solve_branch_price"]

#: Columns returned per machine and pricing round (distinct total times).
_KEEP = 8
#: Dual smoothing weight on the best duals so far (0 turns stabilisation off).
_ALPHA = 0.5


def solve_branch_price(
    problem: Any,
    *,
    time_limit: float | None = None,
    node_limit: int | None = None,
    progress: ProgressCallback | None = None,
    max_cells: int = DEFAULT_MAX_CELLS,
    heuristics: bool = True,
) -> Result:
    """Solve classical P/Q/R||ΣwC exactly by branch and price (column generation + B&B).

    Parameters
    ----------
    problem
        A classical problem whose times are multiples of 0.001 (the DP indexes time).
    time_limit, node_limit
        Budgets (``nodes`` = branch-and-price nodes solved); on expiry the status says
        which, with the best schedule found and a valid lower bound.
    progress
        Called with a :class:`~tavc_sched.scheduling.solvers._common.Progress` after 2 s
        and then once a second.
    max_cells
        Without any limit, refuse (``TooLargeError``) when one pricing round's DP would
        have more cells than this (:func:`dp_cells`).
    heuristics
        ``False``: incumbents come only from integral LP solutions (for testing the tree;
        heuristic schedules are still used to keep the master feasible).

    Examples
    --------
    >>> from tavc_sched.scheduling.reductions import unrelated_problem
    >>> # J1 (w 2) is fast on M1, J2 on M2: apart they finish at 1 and 1 -> 2*1 + 1*1.
    >>> r = solve_branch_price(unrelated_problem([[1.0, 5.0], [5.0, 1.0]], [2.0, 1.0]))
    >>> r.objective, r.status, r.solver
    (3.0, 'optimal', 'branch_price')
    """
    limits = Limits(time_limit, node_limit, progress=progress, solver="branch_price")
    p, w = classical_data(problem, "branch_price")
    n, m = p.shape
    scale = time_scale(p)
    if scale is None:
        raise ModelError(
            "solver 'branch_price' indexes time and needs processing times that are "
            "multiples of 0.001 (use 'enumerate' or 'milp')",
            key="times",
        )
    pt = np.rint(p * scale).astype(np.int64)
    cells = dp_cells(pt)
    if cells > max_cells and limits.unlimited:
        raise TooLargeError(
            f"branch and price: one pricing round would fill {float(cells):.3g} DP cells "
            f"(Σ_j (n+1)(Σ_i p_ij + 1) with times scaled by {scale}; limit "
            f"{float(max_cells):.3g}); use solver 'milp' or give a time or node limit"
        )
    if n == 0:
        schedule, cost = schedule_from_assignment(p, w, np.zeros(0, dtype=int))
        return Result(
            cost, "optimal", cost, schedule, "branch_price", 0, limits.elapsed(), CLASSICAL_CLASS
        )
    search = _BranchPrice(p, w, pt, float(scale), limits, heuristics)
    search.run()
    schedule, cost = schedule_from_assignment(p, w, search.best_assign)
    status = limits.hit or "optimal"
    bound = cost if status == "optimal" else min(cost, search.bound())
    proof = search.certificate() if status == "optimal" and scale == 1.0 else None
    return Result(cost, status, bound, schedule, "branch_price", search.nodes, limits.elapsed(),
                  CLASSICAL_CLASS, certificate=proof)


class _Master:
    """The restricted master LP in HiGHS; columns live for the whole tree and are
    switched off (upper bound 0) at nodes whose branching decisions they violate."""

    def __init__(self, n: int, m: int) -> None:
        import highspy

        self.n, self.m = n, m
        with quiet_stdout():  # HiGHS prints its banner from C when it is created
            self.h = highspy.Highs()
        # No banner, no log: `tavc solve --json` owns stdout.
        self.h.setOptionValue("output_flag", False)
        self.h.setOptionValue("log_to_console", False)
        self.inf = highspy.kHighsInf
        self.optimal = highspy.HighsModelStatus.kOptimal
        lower = np.concatenate([np.ones(n), np.full(m, -self.inf)])
        upper = np.ones(n + m)
        self.h.addRows(
            n + m, lower, upper, 0, np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(0)
        )
        self.cols = np.zeros((0, n), dtype=bool)
        self.mach = np.zeros(0, dtype=np.int64)
        self.cost = np.zeros(0)
        self.index: dict[tuple[int, bytes], int] = {}

    @property
    def size(self) -> int:
        return len(self.mach)

    def add(self, cols: np.ndarray, mach: np.ndarray, cost: np.ndarray) -> None:
        """Add the columns not yet in the pool (a duplicate is only switched back on)."""
        new, again = [], []
        for k in range(len(mach)):
            key = (int(mach[k]), cols[k].tobytes())
            if key in self.index:
                again.append(self.index[key])
            else:
                self.index[key] = self.size + len(new)
                new.append(k)
        if again:
            idx = np.array(again, dtype=np.int32)
            self.h.changeColsBounds(len(idx), idx, np.zeros(len(idx)), np.full(len(idx), self.inf))
        if not new:
            return
        sel = np.array(new)
        c, j, cs = cols[sel], mach[sel], cost[sel]
        counts = c.sum(axis=1) + 1
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int32)
        rows = [np.concatenate([np.flatnonzero(c[k]), [self.n + j[k]]]) for k in range(len(sel))]
        indices = np.concatenate(rows).astype(np.int32)
        self.h.addCols(
            len(sel),
            cs.astype(float),
            np.zeros(len(sel)),
            np.full(len(sel), self.inf),
            len(indices),
            starts,
            indices,
            np.ones(len(indices)),
        )
        self.cols = np.concatenate([self.cols, c])
        self.mach = np.concatenate([self.mach, j])
        self.cost = np.concatenate([self.cost, cs])

    def restrict(self, allowed: np.ndarray) -> None:
        """Switch off every column that puts a job on a machine ``allowed`` forbids."""
        if not self.size:
            return
        bad = (self.cols & ~allowed[:, self.mach].T).any(axis=1)
        upper = np.where(bad, 0.0, self.inf)
        idx = np.arange(self.size, dtype=np.int32)
        self.h.changeColsBounds(self.size, idx, np.zeros(self.size), upper)

    def solve(self) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """Objective, job duals π, machine duals σ and column values of the LP."""
        self.h.run()
        if self.h.getModelStatus() != self.optimal:
            raise SolverError(f"HiGHS ended the master LP with {self.h.getModelStatus()}")
        sol = self.h.getSolution()
        duals = np.asarray(sol.row_dual)
        obj = float(self.h.getInfo().objective_function_value)
        return obj, duals[: self.n], duals[self.n :], np.asarray(sol.col_value)


class _BranchPrice:
    """State of one branch-and-price run."""

    def __init__(self, p: np.ndarray, w: np.ndarray, pt: np.ndarray, scale: float,
                 limits: Limits, heuristics: bool = True) -> None:
        self.p, self.w, self.pt, self.scale, self.limits = p, w, pt, scale, limits
        self.heuristics = heuristics
        self.n, self.m = p.shape
        self.pc = pair_costs(p, w)
        self.order = np.stack([wspt_order(p[:, j], w) for j in range(self.m)]).astype(np.int64)
        # Integer data -> integer objective: bounds may be rounded up.
        self.integral = scale == 1.0 and bool(np.all(w == np.rint(w)))
        self.master = _Master(self.n, self.m)
        self.best = math.inf
        self.best_assign = np.zeros(self.n, dtype=int)
        self.nodes = 0
        self.open: list[tuple[float, int, int, np.ndarray]] = []
        self.current = -math.inf  # bound of the node being solved
        self.center: np.ndarray | None = None  # duals of the best bound of the current node
        # The search tree, for the certificate: node -> (parent, job, machine, side) of the
        # decision that made it (side 1: the job only on that machine, 0: not on it), and
        # node -> the job duals of its best Lagrangian bound (nodes that were solved).
        self.tree: dict[int, tuple[int, int, int, int] | None] = {0: None}
        self.duals: dict[int, np.ndarray] = {}
        self.node_id = 0

    # ------------------------------------------------------------ bounds and incumbent
    def rounded(self, bound: float) -> float:
        if self.integral and math.isfinite(bound):
            return float(math.ceil(bound - 1e-6 * max(1.0, abs(bound))))
        return bound

    def prunable(self, bound: float) -> bool:
        return self.rounded(bound) >= self.best - 1e-9 * max(1.0, abs(self.best))

    def certificate(self) -> dict[str, Any]:
        """The tree and the duals that prove the optimum (``scheduling.certificate``)."""
        nodes = []
        for node, made in sorted(self.tree.items()):
            duals = self.duals.get(node)
            nodes.append({"id": node, "parent": None if made is None else made[0],
                          "branch": None if made is None else list(made[1:]),
                          "duals": None if duals is None else [float(v) for v in duals]})
        return {"integral": self.integral, "nodes": nodes}

    def bound(self) -> float:
        """Least bound over the open nodes and the node in progress (valid at any time)."""
        bounds = [b for b, *_ in self.open]
        if math.isfinite(self.current):
            bounds.append(self.current)
        return min([self.rounded(b) for b in bounds], default=self.best)

    def offer(self, assign: np.ndarray, heuristic: bool = True) -> None:
        if heuristic and not self.heuristics:
            return
        cost = float(assignment_costs(self.p, self.w, assign[None, :])[0])
        if cost < self.best - 1e-9 * max(1.0, abs(cost)):
            self.best, self.best_assign = cost, assign.copy()

    def assignment_columns(self, assign: np.ndarray) -> None:
        """Put the machines of an assignment into the master (it stays feasible)."""
        cols = np.zeros((self.m, self.n), dtype=bool)
        cols[assign, np.arange(self.n)] = True
        costs = np.array([
            float(self.w[self.order[j][cols[j][self.order[j]]]]
                  @ np.cumsum(self.p[self.order[j][cols[j][self.order[j]]], j]))
            for j in range(self.m)
        ])
        keep = cols.any(axis=1)
        self.master.add(cols[keep], np.arange(self.m)[keep], costs[keep])

    # ------------------------------------------------------------ search
    def run(self) -> None:
        n, m = self.n, self.m
        allowed = np.ones((n, m), dtype=bool)
        singles = np.zeros((n * m, n), dtype=bool)
        singles[np.arange(n * m), np.repeat(np.arange(n), m)] = True
        self.master.add(singles, np.tile(np.arange(m), n), (self.w[:, None] * self.p).ravel())
        # Incumbent before anything can stop the search; each job alone on its fastest
        # machine bounds the root (all costs are non-negative).
        first = local_search(
            self.p, self.w, self.pc, greedy_restricted(self.p, self.w, self.pc, allowed), allowed
        )
        self.offer(first)
        seq = 0
        root = float((self.w * self.p.min(axis=1)).sum())
        heapq.heappush(self.open, (root, 0, seq, allowed))
        while self.open:
            if self.prunable(self.open[0][0]):
                heapq.heappop(self.open)  # closed by the incumbent: no limit needed for it
                continue
            if self.limits.exceeded(self.nodes):
                return
            lb, neg_depth, node_seq, allowed = heapq.heappop(self.open)
            self.current = lb
            self.nodes += 1
            self.node_id = node_seq
            outcome = self.solve_node(allowed, lb)
            if outcome is None:  # stopped by a limit: the node stays open
                # Its own sequence number: ``seq`` may be a queued child's, and a tie on
                # (bound, depth, seq) would compare the arrays.
                heapq.heappush(self.open, (self.current, neg_depth, node_seq, allowed))
                self.current = -math.inf
                return
            lb, x = outcome
            self.current = -math.inf
            if x is None or self.prunable(lb):
                continue
            frac = np.minimum(x, 1.0 - x)
            i, j = np.unravel_index(int(np.argmax(frac)), frac.shape)
            one = allowed.copy()
            one[i, :] = False
            one[i, j] = True
            zero = allowed.copy()
            zero[i, j] = False
            for side, child in ((0, zero), (1, one)):  # `one` popped first among equal bounds
                seq += 1
                self.tree[seq] = (node_seq, int(i), int(j), side)
                heapq.heappush(self.open, (lb, neg_depth - 1, seq, child))
        self.open.clear()

    def solve_node(self, allowed: np.ndarray, lb: float) -> tuple[float, np.ndarray | None] | None:
        """Column generation at one node; returns (bound, x or None if closed) or None if
        a limit stopped it."""
        master, limits = self.master, self.limits
        master.restrict(allowed)
        # A schedule that obeys the node's decisions: its columns keep the master feasible.
        if self.nodes == 1 and self.heuristics:
            assign = self.best_assign
        else:
            greedy = greedy_restricted(self.p, self.w, self.pc, allowed)
            assign = local_search(self.p, self.w, self.pc, greedy, allowed)
            self.offer(assign)
        self.assignment_columns(assign)
        center: np.ndarray | None = None
        center_value = -math.inf
        while True:
            limits.report(self.nodes, lambda: (self.best, self.bound()))
            # The node limit counts nodes solved: this one is not yet (node_limit=1 solves
            # the root); time, interrupts and the limit on earlier nodes stop it here.
            if limits.exceeded(self.nodes - 1):
                return None
            obj, pi, sigma, lam = master.solve()
            tol = 1e-7 * max(1.0, abs(obj))
            smooth = center is not None and _ALPHA > 0
            while True:
                sep = _ALPHA * center + (1 - _ALPHA) * pi if smooth else pi
                cols, mach, value, best = price(
                    self.pt, self.w, self.order, allowed, sep, self.scale, _KEEP
                )
                lagrangian = float(sep.sum() + best.sum())
                if lagrangian > center_value:
                    center, center_value = sep.copy(), lagrangian
                    self.duals[self.node_id] = center
                if lagrangian > lb:
                    lb = lagrangian
                    self.current = lb
                if self.prunable(lb):
                    return lb, None
                cost = value + cols @ sep
                reduced = cost - cols @ pi - sigma[mach]
                good = reduced < -tol
                if good.any() or sep is pi:
                    break
                smooth = False  # mispricing: the smoothed duals found nothing; use the LP's
            if not good.any():
                break  # no column prices out at the LP duals: the LP is optimal
            master.add(cols[good], mach[good], cost[good])
        # LP optimal at this node: its solution in x_ij.
        pos = lam > 1e-9
        x = np.zeros((self.n, self.m))
        for k in np.flatnonzero(pos):
            x[master.cols[k], master.mach[k]] += lam[k]
        if np.all(np.minimum(x, 1.0 - x) <= 1e-6):
            self.offer(x.argmax(axis=1), heuristic=False)
            return lb, None
        # Rounding the LP solution, then descent: often the optimum itself.
        rounded = np.where(allowed, x, -1.0).argmax(axis=1)
        self.offer(local_search(self.p, self.w, self.pc, rounded, allowed))
        # lb includes the Lagrangian bound at the LP duals, which equals the LP optimum.
        return lb, x
