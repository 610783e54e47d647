"""Helpers the solver modules share: classical data, Smith's rule, limits."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched.scheduling.schedule import Schedule

#: The schedule class of the classical solvers. Why it is all schedules: with processing
#: times independent of the allocation, idling never shortens anything, and on each machine
#: Smith's exchange argument puts any fixed job set in WSPT order.
CLASSICAL_CLASS = (
    "all non-preemptive schedules of the classical (allocation-independent) instance; "
    "optimal schedules have no idle time and sequence each machine by Smith's rule (WSPT)"
)


def classical_data(problem: Any, solver: str) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(p, w)``: the n x m processing matrix and the weights of a classical problem."""
    if not problem.is_classical:
        raise ModelError(
            f"solver {solver!r} is exact only for classical P/Q/R problems; this problem's "
            f"interaction kind is {problem.interaction.kind!r} (use solver 'bnb')",
            key="interaction.kind",
        )
    p = np.asarray(problem.processing_matrix(), dtype=float).reshape(problem.n, problem.m)
    return p, problem.weights


def equal_weights(w: np.ndarray) -> bool:
    """Whether every weight equals the first (relative 1e-12): the unweighted ΣC case.

    Examples
    --------
    >>> equal_weights(np.array([2.0, 2.0])), equal_weights(np.array([1.0, 2.0]))
    (True, False)
    """
    return len(w) == 0 or bool(np.allclose(w, w[0], rtol=1e-12, atol=0.0))


def wspt_order(p: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Job indices in Smith's order (non-decreasing ``p / w``, ties by index).

    Examples
    --------
    >>> wspt_order(np.array([3.0, 1.0, 2.0]), np.array([1.0, 1.0, 4.0])).tolist()
    [2, 1, 0]
    """
    # Comparing p_a * w_b with p_b * w_a would avoid the division, but the ratio is exact
    # enough for ordering and ties (equal ratios) do not change the objective.
    return np.lexsort((np.arange(len(p)), p / w))


def sequence_cost(p: np.ndarray, w: np.ndarray) -> float:
    """``Σ w_i C_i`` of processing jobs with times ``p`` and weights ``w`` in the given order.

    Examples
    --------
    >>> sequence_cost(np.array([1.0, 2.0]), np.array([1.0, 1.0]))  # C = 1, 3
    4.0
    """
    return float(w @ np.cumsum(p))


def schedule_from_assignment(
    p: np.ndarray, w: np.ndarray, assign: np.ndarray
) -> tuple[Schedule, float]:
    """WSPT-sequence each machine's jobs; return the schedule and its ``Σ w C``."""
    m = p.shape[1]
    seqs, total = [], 0.0
    for j in range(m):
        jobs = np.flatnonzero(assign == j)
        order = jobs[wspt_order(p[jobs, j], w[jobs])]
        seqs.append([int(i) for i in order])
        total += sequence_cost(p[order, j], w[order])
    return Schedule(seqs), total


def identical_machine_groups(columns: np.ndarray) -> list[int]:
    """Per machine, the index of the first machine with an identical column (its group)."""
    m = columns.shape[1]
    rep = list(range(m))
    for j in range(m):
        for k in range(j):
            if rep[k] == k and np.array_equal(columns[:, j], columns[:, k]):
                rep[j] = k
                break
    return rep


@dataclass
class Limits:
    """Wall-clock and node budgets of one solve; ``hit`` names the one that stopped it."""

    time_limit: float | None = None
    node_limit: int | None = None
    started: float = field(default_factory=time.perf_counter)
    hit: str | None = None

    def __post_init__(self) -> None:
        if self.time_limit is not None and not self.time_limit > 0:
            raise ModelError(
                f"expected a time limit > 0 seconds, got {self.time_limit!r}", key="time_limit"
            )
        if self.node_limit is not None and not self.node_limit >= 1:
            raise ModelError(
                f"expected a node limit >= 1, got {self.node_limit!r}", key="node_limit"
            )

    @property
    def unlimited(self) -> bool:
        return self.time_limit is None and self.node_limit is None

    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    def exceeded(self, nodes: int) -> bool:
        """True (and remember why) once a budget is used up."""
        if self.node_limit is not None and nodes >= self.node_limit:
            self.hit = "node_limit"
        elif self.time_limit is not None and self.elapsed() >= self.time_limit:
            self.hit = "time_limit"
        return self.hit is not None
