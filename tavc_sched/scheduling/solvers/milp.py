"""Exact P/Q/R||ΣwC as a mixed-integer linear programme, solved by HiGHS (``highspy``).

Formulation (exact, compact). ``x_ij = 1`` when job i runs on machine j. Because each
machine is WSPT-sequenced in an optimal schedule, the order of any two jobs a, b on
machine j is known in advance, and their sharing j costs ``pair[j, a, b]`` (the later
job's weight times the earlier job's time, :func:`~tavc_sched.scheduling.solvers.enumerate.pair_costs`).
So ``Σ w C = Σ w_i p_ij x_ij + Σ pair[j, a, b] x_aj x_bj``; the products are linearised by
``z_abj >= x_aj + x_bj - 1``, ``z >= 0`` (costs are non-negative and we minimise, so no
upper bounds are needed). Identical machines are made distinguishable by allowing job i
only on the first i + 1 machines of its identical group (relabel machines by their
smallest job), which removes symmetric copies without cutting off any optimum.

HiGHS runs with relative and absolute gap tolerances of ~0, so ``optimal`` means proven
optimal, not "within 0.01 %" (the HiGHS default). The model is passed to ``highspy``
directly (not through cvxpy) so that HiGHS's MIP callback can report progress and stop
the search on Ctrl-C.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tavc_sched._errors import SolverError, TooLargeError
from tavc_sched.scheduling.solvers._common import (
    CLASSICAL_CLASS,
    Limits,
    ProgressCallback,
    classical_data,
    identical_machine_groups,
    quiet_stdout,
    schedule_from_assignment,
)
from tavc_sched.scheduling.solvers.enumerate import greedy_assignment, pair_costs
from tavc_sched.scheduling.solvers.result import Result

__all__ = ["solve_milp", "DEFAULT_MAX_PAIRS"]

#: Refuse instances whose linearisation needs more pair variables (m n (n-1) / 2) than this.
DEFAULT_MAX_PAIRS = 200_000


def solve_milp(
    problem: Any,
    *,
    time_limit: float | None = None,
    node_limit: int | None = None,
    progress: ProgressCallback | None = None,
    max_pairs: int = DEFAULT_MAX_PAIRS,
) -> Result:
    """Solve classical P/Q/R||ΣwC exactly with a MILP (HiGHS).

    On a time or node limit, or an interrupt, the result carries HiGHS's incumbent (or, if
    it has none, a greedy WSPT schedule) and HiGHS's dual bound as ``best_bound``.
    ``progress`` is called from HiGHS's MIP callback (2 s in, then once a second) with its
    incumbent, dual bound and node count; a ``KeyboardInterrupt`` from it, or Ctrl-C under
    ``solve``, stops HiGHS with status ``interrupted``.

    Examples
    --------
    >>> from tavc_sched.scheduling.reductions import identical_problem
    >>> # P2 with (p, w) = (2, 1), (2, 1), (1, 3). J3 alone and J1, J2 together cost
    >>> # 3*1 + (1*2 + 1*4) = 9; {J3, J1} on M1 (C = 1, 3) and J2 on M2 (C = 2) cost 3 + 3 + 2 = 8.
    >>> solve_milp(identical_problem([2.0, 2.0, 1.0], [1.0, 1.0, 3.0], m=2)).objective
    8.0
    """
    limits = Limits(time_limit, node_limit, progress=progress, solver="milp")
    p, w = classical_data(problem, "milp")
    n, m = p.shape
    pc = pair_costs(p, w)
    a_idx, b_idx = np.triu_indices(n, k=1)
    j_idx = np.repeat(np.arange(m), len(a_idx))
    a_all, b_all = np.tile(a_idx, m), np.tile(b_idx, m)
    coef = pc[j_idx, a_all, b_all]
    keep = coef > 0  # a zero-cost pair needs no variable
    j_idx, a_all, b_all, coef = j_idx[keep], a_all[keep], b_all[keep], coef[keep]
    n_pairs = len(coef)
    if n_pairs > max_pairs:
        raise TooLargeError(
            f"the MILP would need {n_pairs} pair variables (m n (n-1) / 2 = {m * n * (n - 1) // 2}); "
            f"limit {max_pairs}"
        )
    if n == 0:
        schedule, cost = schedule_from_assignment(p, w, np.zeros(0, dtype=int))
        return Result(cost, "optimal", cost, schedule, "milp", 0, limits.elapsed(), CLASSICAL_CLASS)

    greedy = greedy_assignment(p, w, pc)
    # HiGHS treats a cost of 1e20 or more as infinite; w p can reach 1e24 within the model
    # limit (docs/model-format.md). Costs are scaled by a power of two, so the largest is
    # in [1, 2) and no bit of any cost is lost; bounds are scaled back.
    largest = max(float((w[:, None] * p).max()), float(coef.max()) if len(coef) else 0.0)
    scale = 2.0 ** math.floor(math.log2(largest)) if largest > 0 else 1.0
    h = _build(p, w / scale, coef / scale, j_idx, a_all, b_all)
    if time_limit is not None:
        h.setOptionValue("time_limit", float(max(time_limit - limits.elapsed(), 1e-3)))
    if node_limit is not None:
        h.setOptionValue("mip_max_nodes", int(node_limit))
    greedy_cost = schedule_from_assignment(p, w, greedy)[1]
    # The best dual bound HiGHS reported so far (costs are non-negative: 0 is valid before
    # it has one); the final bound is never below what a progress line printed.
    best_dual = [0.0]

    def callback(event: Any) -> None:
        out = event.data_out
        nodes = int(out.mip_node_count)
        incumbent = min(float(out.mip_primal_bound) * scale, greedy_cost)
        bound = float(out.mip_dual_bound) * scale
        if math.isfinite(bound):
            best_dual[0] = max(best_dual[0], bound)
        limits.report(nodes, lambda: (incumbent, best_dual[0]))
        if limits.hit is not None or limits.exceeded(0):
            event.data_in.user_interrupt = True

    def stop_check(event: Any) -> None:
        # Simplex iterations (root LP, cuts) run long between MIP callbacks: poll here too.
        if limits.hit is not None or limits.exceeded(0):
            event.data_in.user_interrupt = True

    h.cbMipInterrupt.subscribe(callback)
    h.cbSimplexInterrupt.subscribe(stop_check)
    h.run()
    info = h.getInfo()
    nodes = int(info.mip_node_count)
    dual = float(info.mip_dual_bound) * scale
    model_status = h.modelStatusToString(h.getModelStatus())
    schedule, cost = schedule_from_assignment(p, w, greedy)
    if info.primal_solution_status == 2:  # HiGHS has a feasible solution: the better one
        x = np.asarray(h.getSolution().col_value)[: n * m].reshape(n, m)
        found = schedule_from_assignment(p, w, x.argmax(axis=1))
        if found[1] <= cost:
            schedule, cost = found
    if model_status == "Optimal":
        status, bound = "optimal", cost
    elif model_status in ("Time limit reached", "Solution limit reached", "Interrupted by user"):
        if limits.hit is not None:
            status = limits.hit
        elif node_limit is not None and nodes >= node_limit:
            status = "node_limit"
        elif model_status == "Interrupted by user":
            status = "interrupted"
        else:
            status = "time_limit"
        bound = max(best_dual[0], dual) if math.isfinite(dual) else best_dual[0]
    else:
        raise SolverError(f"HiGHS ended with status {model_status!r} on a feasible MILP")
    return Result(
        cost, status, min(bound, cost), schedule, "milp", nodes, limits.elapsed(), CLASSICAL_CLASS
    )


def _build(
    p: np.ndarray,
    w: np.ndarray,
    coef: np.ndarray,
    j_idx: np.ndarray,
    a_all: np.ndarray,
    b_all: np.ndarray,
) -> Any:
    """The MILP in a fresh, silent HiGHS instance: x (n m binaries), then z (pairs)."""
    import highspy

    n, m = p.shape
    n_pairs = len(coef)
    with quiet_stdout():  # the banner is printed from C when HiGHS is created
        h = highspy.Highs()
    # No banner, no log: `tavc solve --json` owns stdout.
    for key, value in (
        ("output_flag", False),
        ("log_to_console", False),
        ("mip_rel_gap", 0.0),
        ("mip_abs_gap", 1e-9),
    ):
        h.setOptionValue(key, value)
    inf = highspy.kHighsInf
    n_x = n * m
    upper = np.ones(n_x)
    group = identical_machine_groups(p)
    for g in sorted(set(group)):
        members = [j for j in range(m) if group[j] == g]
        for i in range(n):
            for r, j in enumerate(members):
                if r > i:
                    upper[i * m + j] = 0.0  # symmetry: job i only on its group's first i+1
    costs = np.concatenate([(w[:, None] * p).ravel(), coef])
    lower = np.zeros(n_x + n_pairs)
    uppers = np.concatenate([upper, np.full(n_pairs, inf)])
    none = np.zeros(0, dtype=np.int32)
    h.addCols(n_x + n_pairs, costs, lower, uppers, 0, none, none, np.zeros(0))
    h.changeColsIntegrality(
        n_x, np.arange(n_x, dtype=np.int32), np.full(n_x, highspy.HighsVarType.kInteger)
    )
    # Rows: Σ_j x_ij = 1 per job; z_k - x_aj - x_bj >= -1 per pair.
    one_idx = np.arange(n_x, dtype=np.int32)
    h.addRows(
        n, np.ones(n), np.ones(n), n_x, (np.arange(n) * m).astype(np.int32), one_idx, np.ones(n_x)
    )
    if n_pairs:
        idx = np.stack([n_x + np.arange(n_pairs), a_all * m + j_idx, b_all * m + j_idx], axis=1)
        vals = np.tile([1.0, -1.0, -1.0], n_pairs)
        h.addRows(
            n_pairs,
            np.full(n_pairs, -1.0),
            np.full(n_pairs, inf),
            3 * n_pairs,
            (3 * np.arange(n_pairs)).astype(np.int32),
            idx.ravel().astype(np.int32),
            vals,
        )
    return h
