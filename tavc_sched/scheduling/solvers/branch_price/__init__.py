"""Branch and price for classical R||ΣwC (column generation over WSPT machine schedules).

See :mod:`.solver` for the method, :mod:`.pricing` for the DP and :mod:`.heuristic` for
the upper bounds.
"""

from tavc_sched.scheduling.solvers.branch_price.solver import (
    DEFAULT_MAX_CELLS,
    dp_cells,
    solve_branch_price,
    time_scale,
)

__all__ = ["solve_branch_price", "DEFAULT_MAX_CELLS", "dp_cells", "time_scale"]
