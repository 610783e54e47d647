"""Vacancy predictions: what happens when a robot leaves (paper §3 and §6.1).

Remove one robot from class ``k`` of an allocation with ``n_k`` robots there. The slot
it leaves is worth ``s[k, n_k]``. Another robot can only gain the system something by
leaving the least valuable slot it occupies — the *last* slot of its class,
``s[k', n_k']`` — so a **vacancy** is created when the freed slot is worth more than the
least valuable last-filled slot elsewhere. Then one robot moves into the freed slot,
which may free a slot elsewhere: a *vacancy chain*.

Two answers are given, never mixed up:

* the **optimal chain**: moves from the allocation after the removal to the nearest
  slot-optimal allocation of the remaining robots (each move fills the current vacancy
  from a class with a surplus, so the vacancy travels along the chain);
* the **equilibrium chain**: what average-reward learners do (Eq. 8), i.e. improving
  moves of single robots under payoffs ``w_k c[k, n] / n`` until nobody gains — which
  need not end at the slot optimum.

The paper's breakdown experiments (§6.1) are the test cases: with identical circuits
and ``w = (2200, 2000)``, removing a high-circuit robot from 3:3 creates a vacancy that a
low-circuit robot fills (3:2); removing a low-circuit robot creates none.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tavc_sched._errors import ModelError
from tavc_sched.games.slots import (
    Counts,
    _check_counts,
    average_rewards,
    brute_force_allocations,
    slot_values,
    throughput,
)
from tavc_sched.model._check import check_index

Move = tuple[int, int]  # (from class, to class)


@dataclass(frozen=True)
class VacancyPrediction:
    """Result of :func:`predict_vacancy` (classes by index)."""

    removed_class: int
    before: Counts
    after: Counts
    freed_slot_value: float
    least_occupied_slot_value: float | None
    least_occupied_class: int | None
    vacancy: bool
    optimal: Counts
    optimal_moves: list[Move]
    equilibrium: Counts
    equilibrium_moves: list[Move]
    throughput_after: float
    throughput_optimal: float
    throughput_equilibrium: float


def optimal_moves(start: Sequence[int], target: Sequence[int], first_vacancy: int, s: np.ndarray) -> list[Move]:
    """Single-robot moves from ``start`` to ``target`` ordered as a vacancy chain.

    The vacancy starts at ``first_vacancy``; each move fills the current vacancy (a class
    below its target) from a class above its target — the one whose last slot is least
    valuable — and the vacancy moves to the donor.

    Examples
    --------
    >>> optimal_moves((2, 3), (3, 2), 0, np.zeros((2, 4)))
    [(1, 0)]
    """
    cur = list(start)
    moves: list[Move] = []
    vac = first_vacancy
    while cur != list(target):
        if cur[vac] >= target[vac]:
            vac = next(k for k in range(len(cur)) if cur[k] < target[k])
        donors = [k for k in range(len(cur)) if cur[k] > target[k]]
        donor = min(donors, key=lambda k: (s[k, cur[k]], k))
        cur[donor] -= 1
        cur[vac] += 1
        moves.append((donor, vac))
        vac = donor
    return moves


def equilibrium_moves(c: np.ndarray, w: Sequence[float], start: Sequence[int], *, max_steps: int = 10_000) -> tuple[Counts, list[Move]]:
    """Improving moves of single robots under average rewards, largest gain first.

    Ends at an equilibrium of the average-reward game (count-based games have a
    potential, so this terminates).

    Examples
    --------
    >>> t = [[60, 62, 66, 75, 90, 110]] * 2
    >>> from tavc_sched.games.slots import frequencies_from_times
    >>> equilibrium_moves(frequencies_from_times(t), [2200, 2000], (2, 3))
    ((3, 2), [(1, 0)])
    """
    a = average_rewards(c, w)
    K, N1 = a.shape
    cur = list(start)
    tol = 1e-12 * max(1.0, float(np.nanmax(np.abs(a))))
    moves: list[Move] = []
    for _ in range(max_steps):
        best_gain, best_move = tol, None
        for k in range(K):
            if cur[k] == 0:
                continue
            for j in range(K):
                if j == k or cur[j] + 1 >= N1:
                    continue
                gain = a[j, cur[j] + 1] - a[k, cur[k]]
                if gain > best_gain:
                    best_gain, best_move = gain, (k, j)
        if best_move is None:
            return tuple(cur), moves
        cur[best_move[0]] -= 1
        cur[best_move[1]] += 1
        moves.append(best_move)
    raise ModelError(f"no equilibrium after {max_steps} improving moves")


def predict_vacancy(c: np.ndarray, w: Sequence[float], counts: Sequence[int], remove_class: int) -> VacancyPrediction:
    """Predict whether removing a robot from ``remove_class`` creates a vacancy, and what follows.

    Examples
    --------
    The paper's breakdown experiments with an interference profile where the fourth
    robot on a circuit costs 13.6 % more time than the third (t[4] / t[3] > 1.1):

    >>> from tavc_sched.games.slots import frequencies_from_times
    >>> c = frequencies_from_times([[60, 62, 66, 75, 90, 110]] * 2)
    >>> high = predict_vacancy(c, [2200, 2000], (3, 3), 0)
    >>> high.vacancy, high.optimal, high.optimal_moves
    (True, (3, 2), [(1, 0)])
    >>> low = predict_vacancy(c, [2200, 2000], (3, 3), 1)
    >>> low.vacancy, low.optimal, low.optimal_moves
    (False, (3, 2), [])
    """
    s = slot_values(c, w)
    w = np.asarray(w, float)
    counts = _check_counts(np.asarray(c, float), counts)
    K = s.shape[0]
    check_index(remove_class, "remove_class", K, "class")
    if counts[remove_class] == 0:
        raise ModelError(f"allocation {counts} has no robot on class {remove_class} to remove",
                         key="remove_class")
    after = list(counts)
    after[remove_class] -= 1
    after = tuple(after)
    freed = float(s[remove_class, counts[remove_class]])
    occupied = [(float(s[k, after[k]]), k) for k in range(K) if after[k] > 0 and k != remove_class]
    least, least_k = min(occupied) if occupied else (None, None)
    tol = 1e-12 * max(1.0, float(np.abs(s).max()))
    vacancy = least is not None and freed > least + tol
    n_left = sum(after)
    allocs = brute_force_allocations(c, w, n_left)
    best_t = allocs[0].throughput
    optima = [a.counts for a in allocs if a.throughput >= best_t - tol * max(1, n_left)]
    target = min(optima, key=lambda o: (sum(abs(x - y) for x, y in zip(o, after, strict=True)), o))
    moves = optimal_moves(after, target, remove_class, s)
    eq, eq_moves = equilibrium_moves(c, w, after)
    return VacancyPrediction(
        remove_class, counts, after, freed, least, least_k, bool(vacancy), target, moves, eq, eq_moves,
        throughput(c, w, after), throughput(c, w, target), throughput(c, w, eq),
    )
