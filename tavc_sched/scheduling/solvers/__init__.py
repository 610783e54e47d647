"""Exact solvers for ΣwC scheduling, one per module, behind one :func:`solve` dispatcher.

===============  ==============================================  ===========================
solver           problems                                        exact over
===============  ==============================================  ===========================
``wspt``         classical, one machine (1||ΣwC)                 all schedules
``assignment``   classical, equal weights (P/Q/R||ΣC)            all schedules
``enumerate``    classical P/Q/R||ΣwC                            all schedules
``milp``         classical P/Q/R||ΣwC (HiGHS)                    all schedules
``branch_price`` classical P/Q/R||ΣwC, times multiples of 0.001  all schedules
``bnb``          any, in particular R_ID|sc|ΣwC                  starts at 0 or a completion
===============  ==============================================  ===========================
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from tavc_sched._errors import ModelError
from tavc_sched.scheduling.solvers._common import (
    Limits,
    Progress,
    ProgressCallback,
    equal_weights,
    interrupt_on_sigint,
)
from tavc_sched.scheduling.solvers.result import STATUSES, Result

__all__ = ["solve", "choose_solver", "SOLVERS", "Result", "STATUSES", "Progress"]

SOLVERS = ("auto", "enumerate", "milp", "bnb", "wspt", "assignment", "branch_price")

#: ``auto`` enumerates classical instances with at most this many assignments (m^n)...
AUTO_ENUMERATE_MAX = 2 * 10**6
#: ...and tries larger ones without branch and price by enumeration for this many nodes
#: (a few seconds) before handing over to the MILP.
AUTO_ENUMERATE_NODES = 2 * 10**7


def _branch_price_fits(problem: Any, *, sized: bool = True) -> bool:
    """Integral-enough times and (``sized``) a pricing DP of acceptable size (no refusal)."""
    import numpy as np

    from tavc_sched.scheduling.solvers.branch_price.sizes import (
        DEFAULT_MAX_CELLS,
        dp_cells,
        time_scale,
    )

    p = np.asarray(problem.processing_matrix(), dtype=float).reshape(problem.n, problem.m)
    scale = time_scale(p)
    return scale is not None and (not sized or dp_cells(np.rint(p * scale)) <= DEFAULT_MAX_CELLS)


def choose_solver(problem: Any, *, limited: bool = False) -> str:
    """The solver ``solve(problem, solver="auto")`` uses.

    Classical one-machine problems: ``wspt``; classical with equal weights:
    ``assignment``; other classical: ``enumerate`` up to 2e6 assignments (m^n; both it
    and branch and price take milliseconds there, enumeration without the ~0.5 s of
    loading numba's cached DP and HiGHS), else ``branch_price`` when times are
    multiples of 0.001 and its pricing DP is not refused (measured, benchmarks/: 4 x 20
    random R||ΣwC 0.014-0.023 s against enumeration's 0.035-0.64 s; 4 x 40 0.08-0.16 s,
    where enumeration and the MILP do not prove optimality in 10 s), else
    ``enumerate+milp`` (enumeration with a node budget, then the MILP);
    interaction-dependent: ``bnb``.

    ``limited``: the run has a time or node limit. Branch and price then runs at any
    size (its refusal guards only unlimited runs, and a stopped search still reports a
    valid bound), so it is chosen whenever the times are multiples of 0.001: on the
    UPMSP-TWCT benchmark's 16 x 200 and 20 x 200 instances, whose DP exceeds the
    refusal size, it proves the optimum in seconds where enumeration and the MILP leave
    gaps of 7-11 % after 60 s (docs/scheduling.md).

    Examples
    --------
    >>> import numpy as np
    >>> from tavc_sched.scheduling.reductions import unrelated_problem
    >>> choose_solver(unrelated_problem(np.ones((12, 4)), np.arange(1.0, 13.0)))
    'branch_price'
    >>> choose_solver(unrelated_problem(np.full((12, 4), 1 / 3), np.arange(1.0, 13.0)))
    'enumerate+milp'
    >>> big = unrelated_problem(np.full((100, 2), 1000.0), np.arange(1.0, 101.0))
    >>> choose_solver(big), choose_solver(big, limited=True)
    ('enumerate+milp', 'branch_price')
    """
    if not problem.is_classical:
        return "bnb"
    if problem.m == 1:
        return "wspt"
    if equal_weights(problem.weights):
        return "assignment"
    if problem.m**problem.n <= AUTO_ENUMERATE_MAX:
        return "enumerate"
    return "branch_price" if _branch_price_fits(problem, sized=not limited) else "enumerate+milp"


def _solver_function(name: str) -> Callable[..., Result]:
    # Imported on demand: the MILP and branch and price load HiGHS (and numba).
    if name == "wspt":
        from tavc_sched.scheduling.solvers.wspt import solve_wspt as fn
    elif name == "assignment":
        from tavc_sched.scheduling.solvers.assignment import solve_assignment as fn
    elif name == "enumerate":
        from tavc_sched.scheduling.solvers.enumerate import solve_enumerate as fn
    elif name == "milp":
        from tavc_sched.scheduling.solvers.milp import solve_milp as fn
    elif name == "branch_price":
        from tavc_sched.scheduling.solvers.branch_price.solver import solve_branch_price as fn
    else:
        from tavc_sched.scheduling.solvers.bnb import solve_bnb as fn
    return fn


def solve(
    problem: Any,
    solver: str = "auto",
    *,
    time_limit: float | None = None,
    node_limit: int | None = None,
    progress: ProgressCallback | None = None,
) -> Result:
    """Solve ``problem`` (minimise Σ w_i C_i) with the named solver.

    Parameters
    ----------
    problem
        A :class:`tavc_sched.model.Problem` with jobs, or the path of a model file
        (loaded with :func:`tavc_sched.model.load_problem`).
    solver
        One of :data:`SOLVERS`; ``"auto"`` picks by :func:`choose_solver`.
    time_limit
        Seconds of wall clock; on expiry the status is ``"time_limit"``.
    node_limit
        Search nodes; on expiry the status is ``"node_limit"`` (MILP: HiGHS nodes).
    progress
        Called with a :class:`Progress` (incumbent, bound, gap, nodes) 2 s into the search
        and then once a second, by the solvers that search (``enumerate``, ``bnb``,
        ``branch_price``, and ``milp`` from HiGHS's MIP callback). If it raises
        ``KeyboardInterrupt`` the search stops with status ``"interrupted"``.

    Returns
    -------
    Result
        ``schedule_class`` states exactly which schedules the optimum is over. While
        ``solve`` runs, the first Ctrl-C (SIGINT) stops the search the same way:
        status ``"interrupted"``, the best schedule found, a valid bound (a second
        Ctrl-C raises ``KeyboardInterrupt``).

    Raises
    ------
    TypeError
        An argument of the wrong type (``time_limit="5"``, ``node_limit=2.5``, a problem
        that is neither a Problem nor a path); the message says what to pass.
    ModelError
        Unknown solver, a solver that is not exact for this problem, a limit out of
        range, or a model file that does not validate.
    TooLargeError
        The chosen exact solver would not finish; the message gives the estimated size.

    Examples
    --------
    >>> from tavc_sched.scheduling.reductions import identical_problem
    >>> # 1||ΣwC: WSPT order J2 (p/w = 0.5), J1 (3): C = 1, 4 -> 2*1 + 1*4 = 6
    >>> r = solve(identical_problem([3.0, 1.0], [1.0, 2.0], m=1))
    >>> r.objective, r.solver, r.status
    (6.0, 'wspt', 'optimal')

    A model file's path works too:

    >>> from tavc_sched.model import model_path
    >>> solve(model_path("teaching/idling.toml")).objective
    3.0
    """
    from tavc_sched.model.io import as_problem

    problem = as_problem(problem)
    if not isinstance(solver, str):
        raise TypeError(f"solver must be a str, one of {', '.join(SOLVERS)}; got "
                        f"{type(solver).__name__} {solver!r}")
    if solver not in SOLVERS:
        raise ModelError(
            f"unknown solver {solver!r}; expected one of {', '.join(SOLVERS)}", key="solver"
        )
    # Check the budgets here too: the portfolio uses node_limit before any solver does.
    Limits(time_limit, node_limit, progress=progress)
    limited = time_limit is not None or node_limit is not None
    name = choose_solver(problem, limited=limited) if solver == "auto" else solver
    with interrupt_on_sigint():
        if name == "enumerate+milp":
            return _portfolio(problem, time_limit, node_limit, progress)
        return _solver_function(name)(
            problem, time_limit=time_limit, node_limit=node_limit, progress=progress
        )


def _portfolio(
    problem: Any,
    time_limit: float | None,
    node_limit: int | None,
    progress: ProgressCallback | None,
) -> Result:
    """Pruned enumeration on a node budget; if it does not prove optimality, the MILP.

    Enumeration with its insertion bound is fastest on unrelated machines but has no
    polynomial bound on its work; the MILP takes over the rest of the time budget. The
    answer keeps the better schedule and the larger of the two valid lower bounds.
    """
    from tavc_sched.scheduling.solvers.enumerate import solve_enumerate
    from tavc_sched.scheduling.solvers.milp import solve_milp

    budget = AUTO_ENUMERATE_NODES if node_limit is None else min(node_limit, AUTO_ENUMERATE_NODES)
    first = solve_enumerate(problem, time_limit=time_limit, node_limit=budget, progress=progress)
    if first.status in ("optimal", "time_limit", "interrupted"):
        return first
    remaining = None if time_limit is None else max(time_limit - first.runtime, 1e-3)
    second = solve_milp(problem, time_limit=remaining, node_limit=node_limit, progress=progress)
    best = min((first, second), key=lambda r: r.objective)
    status = "optimal" if second.status == "optimal" else second.status
    bound = best.objective if status == "optimal" else max(first.best_bound, second.best_bound)
    return Result(
        objective=best.objective,
        status=status,
        best_bound=min(bound, best.objective),
        schedule=best.schedule,
        solver="enumerate+milp",
        nodes=first.nodes + second.nodes,
        runtime=first.runtime + second.runtime,
        schedule_class=best.schedule_class,
    )
