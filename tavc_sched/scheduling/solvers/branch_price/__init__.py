"""Branch and price for classical R||ΣwC (column generation over WSPT machine schedules).

See :mod:`.solver` for the method, :mod:`.pricing` for the DP, :mod:`.heuristic` for the
upper bounds and :mod:`.sizes` for the refusal rule. ``solve_branch_price`` is imported on
first use, so that size checks do not load numba and HiGHS.
"""

from typing import Any

from tavc_sched.scheduling.solvers.branch_price.sizes import DEFAULT_MAX_CELLS, dp_cells, time_scale

__all__ = ["solve_branch_price", "DEFAULT_MAX_CELLS", "dp_cells", "time_scale"]


def __getattr__(name: str) -> Any:
    if name == "solve_branch_price":
        from tavc_sched.scheduling.solvers.branch_price.solver import solve_branch_price

        return solve_branch_price
    raise AttributeError(name)
