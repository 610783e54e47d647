"""Pure Nash equilibria by one vectorised pass per player.

A profile ``s`` is a pure Nash equilibrium when no player ``i`` can gain by changing its
own strategy: ``u_i(s) >= max_t u_i(t, s_-i)``. For all profiles at once this is one
``max`` along player ``i``'s axis of the utility tensor, broadcast back and compared —
``n`` reductions over the whole tensor instead of ``n * sum(s_i)`` payoff look-ups per
profile. With ``epsilon > 0`` the test becomes ``u_i(s) >= max_t u_i(t, s_-i) - epsilon``
(an ε-equilibrium: nobody gains more than ε).
"""

from __future__ import annotations

import numpy as np

from tavc_sched.games.game import Game, Profile, as_game
from tavc_sched.model._check import check_scalar


def equilibrium_mask(game: Game, epsilon: float = 0.0) -> np.ndarray:
    """Boolean array of shape ``game.shape``: True where the profile is an ε-equilibrium.

    Examples
    --------
    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> equilibrium_mask(g).tolist()
    [[False, False], [False, True]]
    """
    game = as_game(game)
    check_scalar(epsilon, "epsilon", float, min_val=0)
    u = game.utilities
    slack = float(epsilon) + game.tolerance
    mask = np.ones(game.shape, dtype=bool)
    for i in range(game.n_players):
        best = u[i].max(axis=i, keepdims=True)
        mask &= u[i] >= best - slack
    return mask


def pure_equilibria(game: Game, epsilon: float = 0.0) -> list[Profile]:
    """All pure (ε-)Nash equilibria, as profiles in row-major order.

    Parameters
    ----------
    game
        The game.
    epsilon
        Nobody may gain more than ``epsilon`` by a unilateral change (0: exact Nash).

    Examples
    --------
    Table 5 of the paper (processing times): the only equilibrium is ``[k2, k2]``.

    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> pure_equilibria(g)
    [(1, 1)]
    >>> pure_equilibria(g, epsilon=1.0)   # every defection saves exactly 1 time unit
    [(0, 0), (0, 1), (1, 0), (1, 1)]
    """
    game = as_game(game)
    return [tuple(int(x) for x in row) for row in np.argwhere(equilibrium_mask(game, epsilon))]


def pure_regret(game: Game) -> np.ndarray:
    """Largest gain any player has from a unilateral change, for every profile.

    Examples
    --------
    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> pure_regret(g).tolist()
    [[1.0, 1.0], [1.0, 0.0]]
    """
    game = as_game(game)
    u = game.utilities
    out = np.zeros(game.shape)
    for i in range(game.n_players):
        np.maximum(out, u[i].max(axis=i, keepdims=True) - u[i], out=out)
    return out
