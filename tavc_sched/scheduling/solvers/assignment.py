"""R||ΣC (equal weights) as an assignment problem (Horn 1973; Bruno, Coffman, Sethi 1974).

If job i is the k-th last job on machine j, it delays itself and the k - 1 jobs after
it, so it contributes ``k * p_ij`` to ``Σ C``. Assigning jobs to (machine, position from
the end) slots at cost ``k * p_ij`` is therefore a linear assignment problem; an optimal
assignment fills positions from the end without gaps, because a gap could be closed by
moving a job to a cheaper (smaller k) slot.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from tavc_sched._errors import ModelError
from tavc_sched.scheduling.schedule import Schedule
from tavc_sched.scheduling.solvers._common import (
    CLASSICAL_CLASS,
    Limits,
    classical_data,
    equal_weights,
    sequence_cost,
)
from tavc_sched.scheduling.solvers.result import Result

__all__ = ["solve_assignment"]


def solve_assignment(
    problem: Any,
    *,
    time_limit: float | None = None,
    node_limit: int | None = None,
    progress: Any = None,
) -> Result:
    """Solve classical P/Q/R||ΣC (all weights equal) exactly in polynomial time.

    Examples
    --------
    >>> from tavc_sched.scheduling.reductions import unrelated_problem
    >>> # Two identical machines, jobs 1, 2, 3: {1, 3} on one and {2} on the other gives
    >>> # C = 1, 4 and 2, so Σ C = 7 (SPT list scheduling agrees).
    >>> solve_assignment(unrelated_problem([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]])).objective
    7.0
    """
    # `progress` is accepted for a uniform signature; this polynomial method never reports.
    limits = Limits(time_limit, node_limit)
    p, w = classical_data(problem, "assignment")
    n, m = p.shape
    if not equal_weights(w):
        raise ModelError(
            "solver 'assignment' is exact only when all job weights are equal (R||ΣC); "
            "use 'enumerate' or 'milp' for weighted problems",
            key="jobs.weight",
        )
    if n == 0:
        return Result(
            0.0,
            "optimal",
            0.0,
            Schedule([[] for _ in range(m)]),
            "assignment",
            0,
            limits.elapsed(),
            CLASSICAL_CLASS,
        )
    k = np.arange(1, n + 1, dtype=float)  # position counted from the end of the machine
    cost = (p[:, :, None] * k[None, None, :]).reshape(n, m * n)
    rows, cols = linear_sum_assignment(cost)
    machine, position = np.divmod(cols, n)
    seqs = []
    for j in range(m):
        mine = rows[machine == j]
        # Larger position-from-the-end means earlier on the machine.
        seqs.append([int(i) for i in mine[np.argsort(-position[machine == j], kind="stable")]])
    # The schedule's own cost: equal to the assignment's when positions have no gaps,
    # never larger otherwise.
    objective = sum(sequence_cost(p[seq, j], w[seq]) for j, seq in enumerate(seqs))
    return Result(
        objective,
        "optimal",
        objective,
        Schedule(seqs),
        "assignment",
        0,
        limits.elapsed(),
        CLASSICAL_CLASS,
    )
