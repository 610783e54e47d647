"""1||ΣwC by Smith's rule (Smith 1956): sequence by non-decreasing ``p_i / w_i``."""

from __future__ import annotations

from typing import Any

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched.scheduling.solvers._common import (
    CLASSICAL_CLASS,
    Limits,
    classical_data,
    schedule_from_assignment,
)
from tavc_sched.scheduling.solvers.result import Result

__all__ = ["solve_wspt"]


def solve_wspt(
    problem: Any,
    *,
    time_limit: float | None = None,
    node_limit: int | None = None,
    progress: Any = None,
) -> Result:
    """Solve a classical single-machine problem exactly by WSPT, in O(n log n).

    Smith's exchange argument: swapping adjacent jobs a, b (a first) changes ``Σ w C`` by
    ``w_a p_b - w_b p_a``, so no order beats non-decreasing ``p / w``.

    Examples
    --------
    >>> from tavc_sched.scheduling.reductions import unrelated_problem
    >>> r = solve_wspt(unrelated_problem([[3.0], [1.0], [2.0]], [1.0, 1.0, 4.0]))
    >>> r.objective, r.schedule.sequences[0][0].job   # order 2, 1, 0: C = 2, 3, 6 -> 8 + 3 + 6
    (17.0, 2)
    """
    # `progress` is accepted for a uniform signature; this polynomial method never reports.
    limits = Limits(time_limit, node_limit)
    p, w = classical_data(problem, "wspt")
    if problem.m != 1:
        raise ModelError(
            f"solver 'wspt' is exact only for one machine (1||ΣwC); this problem has {problem.m} "
            "machines (use 'enumerate', 'milp' or 'assignment')",
            key="machines",
        )
    schedule, cost = schedule_from_assignment(p, w, np.zeros(problem.n, dtype=int))
    return Result(cost, "optimal", cost, schedule, "wspt", 0, limits.elapsed(), CLASSICAL_CLASS)
