"""Exact P/Q/R||ΣwC as a mixed-integer linear programme (cvxpy, solved by HiGHS).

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
optimal, not "within 0.01 %" (the HiGHS default).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from tavc_sched._errors import SolverError, TooLargeError
from tavc_sched.scheduling.solvers._common import (
    CLASSICAL_CLASS,
    Limits,
    Progress,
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
    """Solve classical P/Q/R||ΣwC exactly with a MILP (cvxpy + HiGHS).

    On a time or node limit the result carries HiGHS's incumbent (or, if it has none, a
    greedy WSPT schedule) and HiGHS's dual bound as ``best_bound``. ``progress`` is called
    once, when HiGHS starts (cvxpy passes no callback into HiGHS, so there are no reports
    while it runs, and under ``solve`` a Ctrl-C is only seen when HiGHS returns: the
    status is then ``interrupted`` unless HiGHS proved optimality).

    Examples
    --------
    >>> from tavc_sched.scheduling.reductions import identical_problem
    >>> # P2 with (p, w) = (2, 1), (2, 1), (1, 3). J3 alone and J1, J2 together cost
    >>> # 3*1 + (1*2 + 1*4) = 9; {J3, J1} on M1 (C = 1, 3) and J2 on M2 (C = 2) cost 3 + 3 + 2 = 8.
    >>> solve_milp(identical_problem([2.0, 2.0, 1.0], [1.0, 1.0, 3.0], m=2)).objective
    8.0
    """
    import cvxpy as cp
    import scipy.sparse as sp

    limits = Limits(time_limit, node_limit)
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

    x = cp.Variable(n * m, boolean=True)  # x[i * m + j]
    rows = np.arange(n_pairs)
    pick_a = sp.csr_matrix((np.ones(n_pairs), (rows, a_all * m + j_idx)), shape=(n_pairs, n * m))
    pick_b = sp.csr_matrix((np.ones(n_pairs), (rows, b_all * m + j_idx)), shape=(n_pairs, n * m))
    one_machine = sp.kron(sp.eye(n), np.ones((1, m)), format="csr")
    constraints = [one_machine @ x == 1]
    objective = (w[:, None] * p).ravel() @ x
    if n_pairs:
        z = cp.Variable(n_pairs, nonneg=True)
        constraints.append(z >= pick_a @ x + pick_b @ x - 1)
        objective = objective + coef @ z
    group = identical_machine_groups(p)
    forbidden = []
    for g in sorted(set(group)):
        members = [j for j in range(m) if group[j] == g]
        forbidden += [i * m + j for i in range(n) for r, j in enumerate(members) if r > i]
    if forbidden:
        constraints.append(x[np.array(forbidden)] == 0)
    prob = cp.Problem(cp.Minimize(objective), constraints)
    # output_flag off: the HiGHS banner would otherwise corrupt `tavc solve --json` on stdout.
    options: dict[str, Any] = {
        "mip_rel_gap": 0.0,
        "mip_abs_gap": 1e-9,
        "output_flag": False,
        "log_to_console": False,
    }
    if time_limit is not None:
        options["time_limit"] = float(max(time_limit - limits.elapsed(), 1e-3))
    if node_limit is not None:
        options["mip_max_nodes"] = int(node_limit)
    if progress is not None:
        greedy = schedule_from_assignment(p, w, greedy_assignment(p, w, pc))[1]
        # Costs are non-negative, so 0 is a valid bound before HiGHS has one.
        progress(Progress("milp", greedy, 0.0, 0, limits.elapsed()))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # cvxpy warns "inaccurate" on every time limit
        try:
            with quiet_stdout():
                prob.solve(solver="HIGHS", **options)
        except cp.error.SolverError as exc:
            raise SolverError(f"HiGHS failed on the MILP: {exc}") from exc
    info = prob.solver_stats.extra_stats
    nodes = int(getattr(info, "mip_node_count", 0) or 0)
    dual = float(getattr(info, "mip_dual_bound", -math.inf))
    if x.value is not None:
        assign = np.asarray(x.value).reshape(n, m).argmax(axis=1)
    else:
        assign = greedy_assignment(p, w, pc)
    schedule, cost = schedule_from_assignment(p, w, assign)
    if prob.status == cp.OPTIMAL:
        status, bound = "optimal", cost
    elif limits.exceeded(0) and limits.hit == "interrupted":
        status, bound = "interrupted", dual if math.isfinite(dual) else 0.0
    elif prob.status in (cp.USER_LIMIT, cp.OPTIMAL_INACCURATE):
        hit_nodes = node_limit is not None and nodes >= node_limit
        status = "node_limit" if hit_nodes else "time_limit"
        bound = dual if math.isfinite(dual) else 0.0
    else:
        raise SolverError(f"HiGHS ended with status {prob.status!r} on a feasible MILP")
    return Result(
        cost, status, min(bound, cost), schedule, "milp", nodes, limits.elapsed(), CLASSICAL_CLASS
    )
