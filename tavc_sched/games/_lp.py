"""Solve small cvxpy LPs quietly.

HiGHS prints a copyright banner to the process's standard output (file descriptor 1,
from C++) the first time a solver object is created, whatever ``verbose`` says. That
would corrupt ``tavc nash --json`` output and clutter stderr (the one place a command's
errors go), so solves run with fd 1 sent to the null device; a failure is still reported
from cvxpy's status.
"""

from __future__ import annotations

import contextlib
import os
import sys

from tavc_sched._errors import SolverError


@contextlib.contextmanager
def _stdout_to_devnull():
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # pytest capture, notebooks
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, fd)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, fd)
        os.close(saved)
        os.close(null)


def solve(problem) -> None:
    """Solve a cvxpy problem with HiGHS if installed; raise SolverError unless optimal."""
    import cvxpy as cp

    solver = "HIGHS" if "HIGHS" in cp.installed_solvers() else None
    try:
        with _stdout_to_devnull():
            problem.solve(solver=solver)
    except cp.SolverError as exc:  # pragma: no cover
        raise SolverError(f"LP solver failed: {exc}") from exc
    if problem.status not in ("optimal", "optimal_inaccurate", "infeasible", "unbounded"):
        raise SolverError(f"LP ended with status {problem.status}")
