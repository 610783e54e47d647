"""Correlated equilibria as a linear programme (Aumann 1974).

A correlated equilibrium is a distribution ``p`` over pure profiles such that, when a
mediator draws ``s`` from ``p`` and tells each player only its own ``s_i``, nobody gains
by disobeying: for every player ``i`` and strategies ``a != b``,

    sum_{s_-i} p(a, s_-i) [u_i(b, s_-i) - u_i(a, s_-i)] <= 0.

These constraints are linear in ``p``, so the best and the worst correlated equilibrium
by welfare (the sum of payoffs) are two LPs. Every mixed Nash equilibrium is correlated,
so the correlated range brackets what independent learners can reach. Solved with cvxpy
(HiGHS when available).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from tavc_sched._errors import SolverError
from tavc_sched.games._lp import solve
from tavc_sched.games.game import Game, as_game


@dataclass(frozen=True)
class CorrelatedEquilibrium:
    """A correlated equilibrium: ``distribution`` has shape ``game.shape``."""

    distribution: np.ndarray
    welfare: float
    max_violation: float


def obedience_matrix(game: Game) -> sp.csr_matrix:
    """Rows ``(i, a, b)``: the gain from disobeying ``a -> b``, as a linear form in ``p``."""
    game = as_game(game)
    u = game.utilities
    shape = game.shape
    n_prof = game.n_profiles
    flat = np.arange(n_prof).reshape(shape)
    rows, cols, vals = [], [], []
    r = 0
    for i, s_i in enumerate(shape):
        for a in range(s_i):
            ua = np.take(u[i], a, axis=i)
            idx_a = np.take(flat, a, axis=i).ravel()
            for b in range(s_i):
                if a == b:
                    continue
                gain = (np.take(u[i], b, axis=i) - ua).ravel()
                rows.append(np.full(idx_a.size, r))
                cols.append(idx_a)
                vals.append(gain)
                r += 1
    if not vals:  # every player has one strategy: nothing to disobey
        return sp.csr_matrix((0, n_prof))
    return sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(r, n_prof)
    )


def correlated_equilibrium(game: Game, objective: str = "best") -> CorrelatedEquilibrium:
    """The correlated equilibrium with the best (or ``"worst"``) welfare.

    Welfare is the sum of payoffs; "best" means highest total reward in a reward game
    and lowest total cost in a cost game.

    Examples
    --------
    Table 5 (costs): the prisoner's dilemma has a dominant strategy, so the only
    correlated equilibrium is [k2, k2] with total time 8.

    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> ce = correlated_equilibrium(g, "best")
    >>> round(ce.welfare, 6), np.round(ce.distribution, 6).tolist()
    (8.0, [[0.0, 0.0], [0.0, 1.0]])
    """
    game = as_game(game)
    import cvxpy as cp

    if objective not in ("best", "worst"):
        raise ValueError("objective must be 'best' or 'worst'")
    M = obedience_matrix(game)
    welfare = game.payoffs.sum(axis=0).ravel()
    util_welfare = game.utilities.sum(axis=0).ravel()
    p = cp.Variable(game.n_profiles, nonneg=True)
    # Scale the constraints to O(1) so solver tolerances mean the same for any payoffs.
    scale = game.scale
    cons = [cp.sum(p) == 1]
    if M.shape[0]:
        cons.append((M / scale) @ p <= 0)
    obj = util_welfare / scale @ p
    prob = cp.Problem(cp.Maximize(obj) if objective == "best" else cp.Minimize(obj), cons)
    solve(prob)
    if prob.status not in ("optimal", "optimal_inaccurate"):
        raise SolverError(f"correlated-equilibrium LP ended with status {prob.status}")
    dist = np.clip(np.asarray(p.value), 0, None)
    dist /= dist.sum()
    violation = float(max(0.0, (M @ dist).max())) if M.shape[0] else 0.0
    return CorrelatedEquilibrium(dist.reshape(game.shape), float(welfare @ dist), violation)
