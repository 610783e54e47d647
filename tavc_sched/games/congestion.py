"""Count-based games: congestion games and player-specific congestion games.

In a game built from a homogeneous spatially-classifiable problem (paper Eq. 7) a
robot's payoff depends only on its own class ``k`` and the number ``n_k`` of robots on
that class. Such games are *congestion games* (Rosenthal 1973) and have the potential

    Phi(s) = sum_k sum_{n=1}^{n_k} f_k(n),

so a pure equilibrium always exists, whatever the shape of ``f_k`` (synergy included).

With heterogeneous robots the payoff becomes player-specific, ``f_ik(n)``. Milchtaich
(1996) proves that such a *player-specific congestion game* still has a pure
equilibrium when every ``f_ik`` is non-increasing in the load ``n`` (no synergy) — even
though it generally has no potential. The paper's Table 6 is count-based and
player-specific, but robot m1 *likes* company (its time falls from 4 to 2 when m2
joins): a synergy, which is what Milchtaich's theorem excludes and why no pure
equilibrium exists.

:func:`congestion_structure` recognises these structures from the payoff tensor alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tavc_sched.games.game import Game, as_game


@dataclass(frozen=True)
class CongestionStructure:
    """What :func:`congestion_structure` found.

    kind
        ``"congestion"`` (same ``f_k`` for every player: Rosenthal),
        ``"player_specific"`` (count-based, ``f_ik`` differ), or ``None`` (not count-based).
    tables
        ``tables[i, k, n]`` = player i's payoff on strategy k with n players on it
        (``n = 1..n_players``; column 0 and loads never observed are NaN).
    monotone
        Every ``f_ik`` is non-increasing in the load in the utility sense (payoffs fall
        for reward games, costs rise for cost games): Milchtaich's condition.
    pure_equilibrium_guaranteed
        ``kind == "congestion"`` or monotone player-specific.
    rosenthal_potential
        The Rosenthal potential tensor (payoff orientation) for ``kind == "congestion"``.
    """

    kind: str | None
    tables: np.ndarray | None
    monotone: bool
    rosenthal_potential: np.ndarray | None

    @property
    def pure_equilibrium_guaranteed(self) -> bool:
        """Rosenthal (congestion game) or Milchtaich (monotone player-specific) applies."""
        return self.kind == "congestion" or (self.kind == "player_specific" and self.monotone)

    @property
    def reason(self) -> str:
        """One sentence for reports."""
        if self.kind == "congestion":
            return "count-based with identical players: a congestion game (Rosenthal 1973), so a pure equilibrium exists"
        if self.kind == "player_specific" and self.monotone:
            return "player-specific congestion game with payoffs falling in load (Milchtaich 1996): a pure equilibrium exists"
        if self.kind == "player_specific":
            return "player-specific congestion game with synergy (some payoff rises with load): no existence guarantee"
        return "not count-based"


def congestion_structure(game: Game) -> CongestionStructure:
    """Recognise a (player-specific) congestion game from the payoff tensor.

    Strategies with the same index are taken to be the same resource; all players must
    have the same number of strategies.

    Examples
    --------
    Table 6: count-based, player-specific, and m1's time falls with company (synergy):

    >>> g = Game.from_bimatrix([[2, 4], [4, 2]], [[2, 1], [1, 2]], maximize=False)
    >>> cs = congestion_structure(g)
    >>> cs.kind, cs.monotone, cs.pure_equilibrium_guaranteed
    ('player_specific', False, False)
    >>> cs.tables[0, :, 1:].tolist()   # m1: alone 4, with m2 2, on both classes
    [[4.0, 2.0], [4.0, 2.0]]
    """
    game = as_game(game)
    none = CongestionStructure(None, None, False, None)
    shape = game.shape
    n = game.n_players
    if len(set(shape)) != 1:
        return none
    K = shape[0]
    own = np.indices(shape)
    counts = np.stack([(own == k).sum(axis=0) for k in range(K)])  # (K, *shape)
    tables = np.full((n, K, n + 1), np.nan)
    tol = game.tolerance * 8
    for i in range(n):
        ui = game.payoffs[i]
        recon = np.empty(shape)
        for k in range(K):
            sel = own[i] == k
            load = counts[k][sel]
            vals = ui[sel]
            tables[i, k, load] = vals
            recon[sel] = tables[i, k, load]
        if np.abs(recon - ui).max() > tol:
            return none
    same = bool(np.allclose(tables, tables[:1], atol=tol, equal_nan=True))
    u_tables = tables if game.maximize else -tables
    diffs = np.diff(u_tables[:, :, 1:], axis=2)
    monotone = bool(np.all(np.nan_to_num(diffs, nan=0.0) <= tol))
    phi = None
    if same:
        f = np.nan_to_num(tables[0])
        cum = np.cumsum(f, axis=1)  # cum[k, n] = sum_{m=1..n} f_k(m)  (f_k(0) = 0)
        phi = sum(cum[k][counts[k]] for k in range(K))
    kind = "congestion" if same else "player_specific"
    return CongestionStructure(kind, tables, monotone, phi)


def count_game(f: np.ndarray, *, maximize: bool = True, strategy_names=None) -> Game:
    """Build a count-based game from ``f[i, k, n]`` (player i on k with n players there).

    ``f`` may also be 2-D ``f[k, n]`` together with ``n_players = f.shape[1] - 1``
    identical players. Construction is vectorised: payoff = ``f[i, k, counts_k]``.

    Examples
    --------
    Two identical robots, two classes, crowding halves the payoff:

    >>> g = count_game(np.array([[0, 4, 2], [0, 3, 1.5]]))
    >>> g.payoff((0, 1)), g.payoff((0, 0))
    ((4.0, 3.0), (2.0, 2.0))
    """
    f = np.asarray(f, dtype=float)
    if f.ndim == 2:
        n = f.shape[1] - 1
        f = np.broadcast_to(f, (n, *f.shape))
    n, K, _ = f.shape
    shape = (K,) * n
    own = np.indices(shape)
    counts = np.stack([(own == k).sum(axis=0) for k in range(K)])
    payoffs = np.empty((n, *shape))
    for i in range(n):
        load = np.take_along_axis(counts, own[i][None], axis=0)[0]
        payoffs[i] = f[i][own[i], load]
    names = None if strategy_names is None else (tuple(strategy_names),) * n
    return Game(payoffs, maximize, (), names or (), tuple((tuple(range(K)),) * n))
