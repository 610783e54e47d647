"""Exact potentials (Monderer and Shapley 1996).

A function ``Phi`` on profiles is an *exact potential* when every unilateral change
moves ``Phi`` by exactly the mover's payoff change:
``Phi(t, s_-i) - Phi(s) = u_i(t, s_-i) - u_i(s)`` for all ``i, s, t``.

Monderer and Shapley show that a potential exists exactly when payoff changes sum to
zero around every cycle of unilateral moves, and that the 4-cycles (two players, each
switching once and back) suffice. Rather than testing all 4-cycles we build the only
candidate and verify it: walk from the all-zeros profile to ``s`` changing players one
at a time in a fixed order,

    Phi(s) = sum_i [ u_i(s_1..s_i, 0, ..., 0) - u_i(s_1..s_{i-1}, 0, 0, ..., 0) ],

then check that ``u_i - Phi`` does not depend on player ``i``'s own strategy for every
``i`` — which is the definition above, and holds iff the cycle condition does. Both the
construction and the check are vectorised, so this costs ``O(n * profiles)``.

A game with a potential has a pure equilibrium (the potential's maximum) and the finite
improvement property: every improving move raises ``Phi``.
"""

from __future__ import annotations

import numpy as np

from tavc_sched.games.game import Game, as_game


def candidate_potential(game: Game) -> np.ndarray:
    """The potential built along the fixed path from profile ``(0, ..., 0)`` (see module doc).

    It is an exact potential if and only if :func:`is_exact_potential` accepts it.
    """
    n = game.n_players
    shape = game.shape
    phi = np.zeros(shape)
    for i in range(n):
        ui = game.payoffs[i]
        # u_i with players after i fixed at strategy 0: shape (s_1..s_i, 1, ..., 1)
        head = ui[(slice(None),) * (i + 1) + (0,) * (n - i - 1)]
        head = head.reshape(shape[: i + 1] + (1,) * (n - i - 1))
        step = head - np.take(head, [0], axis=i)
        phi = phi + step
    return phi


def is_exact_potential(game: Game, phi: np.ndarray, *, atol: float | None = None) -> bool:
    """Whether ``phi`` is an exact potential of ``game`` (payoff orientation).

    Examples
    --------
    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> is_exact_potential(g, np.array([[0.0, -1.0], [-1.0, -2.0]]))
    True
    """
    tol = game.tolerance * 8 if atol is None else atol
    for i in range(game.n_players):
        d = game.payoffs[i] - phi
        if np.abs(d - np.take(d, [0], axis=i)).max() > tol:
            return False
    return True


def exact_potential(game: Game) -> np.ndarray | None:
    """Return an exact potential (payoff orientation, ``Phi(0, ..., 0) = 0``) or ``None``.

    For a cost game the potential moves with the costs: improving moves *lower* it.

    Examples
    --------
    Table 5 (processing times) is a potential game; its potential is lowest at [k2, k2]:

    >>> g = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
    >>> exact_potential(g).tolist()
    [[0.0, -1.0], [-1.0, -2.0]]

    Matching pennies (Table 6 is one) has none:

    >>> exact_potential(Game.from_bimatrix([[2, 4], [4, 2]], [[2, 1], [1, 2]])) is None
    True
    """
    game = as_game(game)
    phi = candidate_potential(game)
    return phi if is_exact_potential(game, phi) else None
