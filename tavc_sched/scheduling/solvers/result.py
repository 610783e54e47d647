"""The one result type every solver returns."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from tavc_sched.scheduling.schedule import Schedule

__all__ = ["Result", "STATUSES"]

#: ``optimal``: proven optimal over ``schedule_class``; ``time_limit`` / ``node_limit``: a
#: limit stopped the search, ``schedule`` is the best found and ``best_bound`` a valid lower
#: bound; ``interrupted``: the same after Ctrl-C (or a progress callback raising
#: ``KeyboardInterrupt``); ``infeasible``: no schedule exists in the class.
STATUSES = ("optimal", "time_limit", "infeasible", "node_limit", "interrupted")


@dataclass(frozen=True)
class Result:
    """Outcome of :func:`tavc_sched.scheduling.solvers.solve`.

    Attributes
    ----------
    objective
        ``Σ w_i C_i`` of ``schedule`` (``inf`` when none was found).
    status
        One of :data:`STATUSES`.
    best_bound
        A proven lower bound on the optimum over ``schedule_class`` (equals
        ``objective`` when ``status == "optimal"``).
    schedule
        The best schedule found, or ``None``.
    solver
        Name of the solver that produced the result.
    nodes
        Search nodes (enumeration, branch and bound, MILP) the solver visited.
    runtime
        Wall-clock seconds.
    schedule_class
        A sentence stating exactly which schedules the optimum is over.

    Examples
    --------
    >>> r = Result(3.0, "optimal", 3.0, Schedule([[0]]), "wspt", 0, 0.0, "all schedules")
    >>> r.gap
    0.0
    """

    objective: float
    status: str
    best_bound: float
    schedule: Schedule | None
    solver: str
    nodes: int
    runtime: float
    schedule_class: str
    #: The proof of optimality a third party can recheck (branch and price, optimal only):
    #: the search tree and, per node, job duals whose Lagrangian bound closes it (see
    #: :mod:`tavc_sched.scheduling.certificate`). Not part of :meth:`to_dict`.
    certificate: dict[str, Any] | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")
        if self.nodes < 0 or self.runtime < 0:
            raise ValueError("nodes and runtime must be >= 0")
        if self.status == "optimal" and self.schedule is None:
            raise ValueError("an optimal result needs a schedule")
        tol = 1e-6 * max(1.0, abs(self.objective)) if math.isfinite(self.objective) else 0.0
        if self.best_bound > self.objective + tol:
            raise ValueError(f"best_bound {self.best_bound} exceeds objective {self.objective}")

    def to_dict(self) -> dict[str, Any]:
        """The result as JSON-able data (``tavc solve --json``'s keys; JSON has no
        infinity, so a non-finite number is ``None``); the schedule is the evaluation's.

        Examples
        --------
        >>> Result(3.0, "optimal", 3.0, Schedule([[0]]), "wspt", 0, 0.0, "all").to_dict()["gap"]
        0.0
        """
        def number(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {"objective": number(self.objective), "status": self.status,
                "best_bound": number(self.best_bound), "gap": number(self.gap),
                "solver": self.solver, "nodes": self.nodes, "runtime_s": self.runtime,
                "schedule_class": self.schedule_class}

    @property
    def gap(self) -> float:
        """Relative gap ``(objective - best_bound) / objective`` (0 when optimal)."""
        if self.status == "optimal":
            return 0.0
        if not math.isfinite(self.objective) or self.objective == 0:
            return math.inf
        return max(0.0, (self.objective - self.best_bound) / abs(self.objective))
