"""Upper bounds for branch and price: greedy insertion and move/swap local search.

An assignment (job -> machine) with Smith's order on every machine costs
``Σ_i w_i p_{i x_i} + Σ_{a<b, x_a = x_b} pair[x_a, a, b]``
(:func:`~tavc_sched.scheduling.solvers.enumerate.pair_costs`), so the cost change of moving
one job, or swapping two jobs between machines, is a few table look-ups; the search below
applies the best improving move or swap until none is left (a local optimum).
"""

from __future__ import annotations

import numpy as np

__all__ = ["greedy_restricted", "local_search"]


def greedy_restricted(
    p: np.ndarray, w: np.ndarray, pc: np.ndarray, allowed: np.ndarray
) -> np.ndarray:
    """Cheapest-insertion assignment using only allowed (job, machine) pairs.

    Examples
    --------
    >>> from tavc_sched.scheduling.solvers.enumerate import pair_costs
    >>> p = np.array([[1.0, 3.0], [1.0, 3.0]]); w = np.ones(2)
    >>> greedy_restricted(p, w, pair_costs(p, w), np.array([[True, True], [False, True]])).tolist()
    [0, 1]
    """
    n, m = p.shape
    ins = np.where(allowed, w[:, None] * p, np.inf)
    assign = np.empty(n, dtype=int)
    # Heavy, long jobs first (their placement matters most), as in the enumeration.
    for i in np.argsort(-(w * p.min(axis=1)), kind="stable"):
        j = int(np.argmin(ins[i]))
        assign[i] = j
        ins[:, j] += pc[j, :, i]
    return assign


def local_search(
    p: np.ndarray, w: np.ndarray, pc: np.ndarray, assign: np.ndarray, allowed: np.ndarray
) -> np.ndarray:
    """Best-improvement descent over moves and swaps that keep to ``allowed``.

    Examples
    --------
    >>> from tavc_sched.scheduling.solvers.enumerate import pair_costs
    >>> p = np.array([[1.0, 5.0], [5.0, 1.0]]); w = np.ones(2)
    >>> local_search(p, w, pair_costs(p, w), np.array([1, 0]), np.ones((2, 2), bool)).tolist()
    [0, 1]
    """
    n, m = p.shape
    assign = assign.copy()
    base = np.where(allowed, w[:, None] * p, np.inf)
    jobs = np.arange(n)
    # share[i, j] = Σ_{k on j, k != i} pair[j, i, k]: what job i pays and causes on j.
    share = np.stack([pc[j][:, assign == j].sum(axis=1) for j in range(m)], axis=1)
    tol = 1e-9 * max(1.0, float((w[:, None] * p).max()))
    for _ in range(100 * n):  # each step strictly improves; the cap is only a safeguard
        cur = base[jobs, assign] + share[jobs, assign]
        move = base + share - cur[:, None]
        move[jobs, assign] = np.inf
        i, j = np.unravel_index(int(np.argmin(move)), move.shape)
        best_move = move[i, j]
        # Swap i (on a_i) with k (on a_k): i joins a_k without k, k joins a_i without i.
        ak = assign[None, :]
        ai = assign[:, None]
        half = base[:, assign] + share[:, assign] - pc[assign, jobs[:, None], jobs[None, :]]
        half -= cur[:, None]
        swap = half + half.T
        swap[ai == ak] = np.inf
        s, t = np.unravel_index(int(np.argmin(swap)), swap.shape)
        best_swap = swap[s, t]
        if min(best_move, best_swap) >= -tol:
            break
        if best_move <= best_swap:
            a = assign[i]
            share[:, a] -= pc[a, :, i]
            share[:, j] += pc[j, :, i]
            assign[i] = j
        else:
            a, b = assign[s], assign[t]
            share[:, a] += pc[a, :, t] - pc[a, :, s]
            share[:, b] += pc[b, :, s] - pc[b, :, t]
            assign[s], assign[t] = b, a
    return assign
