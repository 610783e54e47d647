"""Helpers the solver modules share: classical data, Smith's rule, limits, progress."""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched.model._check import check_scalar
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


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Silence file descriptor 1: HiGHS prints its banner from C, past ``output_flag``."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no real stdout (embedded interpreters): nothing to protect
        yield
        return
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)


#: Set by the SIGINT handler that :func:`interrupt_on_sigint` installs; every search polls it
#: through :meth:`Limits.exceeded`, so Ctrl-C stops it like a limit, with a valid bound.
_INTERRUPT = threading.Event()


@contextlib.contextmanager
def interrupt_on_sigint() -> Iterator[None]:
    """While active, the first Ctrl-C asks the running search to stop (status ``interrupted``).

    A second Ctrl-C raises ``KeyboardInterrupt`` as usual, so code that never polls (a
    solver inside C) can still be left. Outside the main thread signals cannot be handled
    and this does nothing.
    """
    _INTERRUPT.clear()
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        if _INTERRUPT.is_set():
            raise KeyboardInterrupt
        _INTERRUPT.set()

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        _INTERRUPT.clear()


@dataclass(frozen=True)
class Progress:
    """A snapshot of a running search, passed to the ``progress`` callback.

    Examples
    --------
    >>> Progress("enumerate", 120.0, 100.0, 5000, 3.2).gap
    0.16666666666666666
    """

    solver: str
    incumbent: float
    bound: float
    nodes: int
    elapsed: float

    @property
    def gap(self) -> float:
        """Relative gap ``(incumbent - bound) / incumbent`` (``inf`` without an incumbent)."""
        if not math.isfinite(self.incumbent) or self.incumbent == 0:
            return math.inf
        return max(0.0, (self.incumbent - self.bound) / abs(self.incumbent))


ProgressCallback = Callable[[Progress], None]

#: Seconds before the first progress report, and between reports (tests set them to 0).
PROGRESS_AFTER = 2.0
PROGRESS_EVERY = 1.0


@dataclass
class Limits:
    """Wall-clock and node budgets of one solve; ``hit`` names the one that stopped it.

    ``progress`` (if given) is called by :meth:`report` first ``progress_after`` seconds
    into the solve and then every ``progress_every`` seconds. A ``KeyboardInterrupt``
    raised by the callback, or a Ctrl-C under :func:`interrupt_on_sigint`, stops the search
    with ``hit == "interrupted"``.
    """

    time_limit: float | None = None
    node_limit: int | None = None
    started: float = field(default_factory=time.perf_counter)
    hit: str | None = None
    progress: ProgressCallback | None = None
    solver: str = ""
    progress_after: float = field(default_factory=lambda: PROGRESS_AFTER)
    progress_every: float = field(default_factory=lambda: PROGRESS_EVERY)

    def __post_init__(self) -> None:
        # Every solver builds its Limits first, so this is the boundary check of the
        # budgets for all of them: time_limit="5" or node_limit=2.5 are TypeErrors.
        check_scalar(self.time_limit, "time_limit", float, min_val=0,
                     include_boundaries="neither", allow_none=True)
        check_scalar(self.node_limit, "node_limit", int, min_val=1, allow_none=True)
        if self.progress is not None and not callable(self.progress):
            raise TypeError(f"progress must be a callable taking a Progress, or None; got "
                            f"{type(self.progress).__name__} {self.progress!r}")
        self._next_report = self.progress_after

    @property
    def unlimited(self) -> bool:
        return self.time_limit is None and self.node_limit is None

    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    def exceeded(self, nodes: int) -> bool:
        """True (and remember why) once a budget is used up or an interrupt arrived."""
        if self.hit is not None:
            return True
        if _INTERRUPT.is_set():
            self.hit = "interrupted"
        elif self.node_limit is not None and nodes >= self.node_limit:
            self.hit = "node_limit"
        elif self.time_limit is not None and self.elapsed() >= self.time_limit:
            self.hit = "time_limit"
        return self.hit is not None

    def report(self, nodes: int, state: Callable[[], tuple[float, float]]) -> None:
        """Call ``progress`` if one is due; ``state()`` gives (incumbent, bound) lazily."""
        if self.progress is None:
            return
        now = self.elapsed()
        if now < self._next_report:
            return
        self._next_report = now + self.progress_every
        incumbent, bound = state()
        try:
            self.progress(Progress(self.solver, incumbent, bound, nodes, now))
        except KeyboardInterrupt:
            self.hit = "interrupted"
