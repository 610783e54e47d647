"""Pricing for the R||ΣwC set-partitioning master: a time-indexed DP per machine.

For machine ``j`` with jobs in Smith's order for ``j`` (``p_ij / w_i`` non-decreasing), a
column is a subset of jobs processed in that order without idling. With job duals ``π``,
the most negative reduced cost is

    F_j = min_S  Σ_{i ∈ S} (w_i C_i - π_i),

and ``F(k, t)`` (first k jobs of the order considered, the chosen ones ending at t) obeys

    F(k, t) = min(F(k-1, t),  F(k-1, t - p_kj) + w_k t - π_k)

(van den Akker, Hoogeveen & van de Velde 1999; Chen & Powell 1999). Time is the state,
so processing times must be integers (the caller scales them). The DP runs in numba:
``cache=True`` writes the compiled code next to this module (or to ``NUMBA_CACHE_DIR``),
so the compile time (~1-2 s) is paid once per machine and Python version, not per run.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["price", "column_cost"]


@njit(cache=True)
def price(
    pt: np.ndarray,
    w: np.ndarray,
    order: np.ndarray,
    allowed: np.ndarray,
    pi: np.ndarray,
    scale: float,
    keep: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover - numba
    """Best columns of every machine for job duals ``pi``.

    Parameters
    ----------
    pt
        n x m integer processing times (already multiplied by ``scale``).
    w
        Weights.
    order
        m x n: per machine, the job indices in Smith's order on that machine.
    allowed
        n x m booleans: job i may go to machine j (branching decisions).
    pi
        Job duals.
    scale
        Times in ``pt`` are ``scale`` times the real ones; costs are in real time.
    keep
        Columns to return per machine: the best ones among distinct end times.

    Returns
    -------
    cols, machine, value, best
        ``cols[k]`` (bool, n) is column k, on ``machine[k]``, with ``value[k]`` =
        Σ (w C - π) over its jobs; ``best[j]`` = min(0, F_j) (the empty column costs 0).
    """
    n, m = pt.shape
    cols = np.zeros((m * keep, n), dtype=np.bool_)
    machine = np.zeros(m * keep, dtype=np.int64)
    value = np.zeros(m * keep)
    best = np.zeros(m)
    count = 0
    for j in range(m):
        horizon = 0
        for i in range(n):
            if allowed[i, j]:
                horizon += pt[i, j]
        f = np.full((n + 1, horizon + 1), np.inf)
        f[0, 0] = 0.0
        reach = 0  # largest t with a finite state so far
        for k in range(n):
            i = order[j, k]
            f[k + 1, : reach + 1] = f[k, : reach + 1]
            if not allowed[i, j]:
                continue
            p = pt[i, j]
            wi = w[i] / scale
            for t in range(reach + p, p - 1, -1):
                prev = f[k, t - p]
                if prev < np.inf:
                    v = prev + wi * t - pi[i]
                    if v < f[k + 1, t]:
                        f[k + 1, t] = v
            reach += p
        last = f[n, : reach + 1]
        rank = np.argsort(last)
        best[j] = min(0.0, last[rank[0]])
        for r in range(min(keep, reach + 1)):
            t = rank[r]
            if not last[t] < -1e-9:
                break
            value[count] = last[t]
            machine[count] = j
            # Backtrack: job k was taken exactly when it strictly improved the state.
            for k in range(n, 0, -1):
                if f[k, t] != f[k - 1, t]:
                    i = order[j, k - 1]
                    cols[count, i] = True
                    t -= pt[i, j]
            count += 1
    return cols[:count], machine[:count], value[:count], best


def column_cost(p: np.ndarray, w: np.ndarray, order: np.ndarray, col: np.ndarray) -> float:
    """``Σ w C`` of the jobs in ``col`` on one machine, in Smith's order ``order``.

    Examples
    --------
    >>> p = np.array([2.0, 1.0, 4.0]); w = np.array([1.0, 1.0, 1.0])
    >>> column_cost(p, w, np.array([1, 0, 2]), np.array([True, True, False]))  # C = 1, 3
    4.0
    """
    jobs = order[col[order]]
    return float(w[jobs] @ np.cumsum(p[jobs]))
