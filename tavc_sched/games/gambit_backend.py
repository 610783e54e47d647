"""Optional back end: equilibria of games with more than two players through pygambit.

Install with ``pip install tavc-sched[gambit]``. Gambit maximises payoffs, so cost games
are negated on the way in and reported back in their own orientation. Every profile
Gambit returns is checked by its maximum regret before it is handed back.

Methods (see the Gambit manual):

* ``"enumpoly"`` -- polynomial systems over supports; aims at all isolated equilibria;
* ``"logit"`` -- follows the logit quantal-response branch to one equilibrium;
* ``"gnm"`` -- global Newton, one or more equilibria;
* ``"enumpure"`` -- pure equilibria only (used by the benchmark as a reference).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from tavc_sched._errors import ModelError, SolverError
from tavc_sched.games.bimatrix import MixedEquilibrium
from tavc_sched.games.game import Game

METHODS = ("enumpoly", "logit", "gnm", "enumpure", "enummixed")


def _gambit():
    try:
        import pygambit
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise SolverError(
            "this needs the optional Gambit back end: pip install 'tavc-sched[gambit]' (pygambit)"
        ) from exc
    return pygambit


def to_gambit(game: Game):
    """The game as a ``pygambit.Game`` (utilities: costs negated)."""
    gbt = _gambit()
    return gbt.Game.from_arrays(*[np.asarray(game.utilities[i]) for i in range(game.n_players)])


def gambit_equilibria(
    game: Game, method: str = "enumpoly", *, max_regret: float | None = None
) -> list[MixedEquilibrium]:
    """Equilibria of an n-player game found by Gambit, each verified by its regret.

    Raises :class:`SolverError` when pygambit is missing or an equilibrium it returns
    fails the regret check.

    Examples
    --------
    >>> g = Game.from_bimatrix([[2, 4], [4, 2]], [[2, 1], [1, 2]], maximize=False)
    >>> [e.as_floats() for e in gambit_equilibria(g, "enummixed")]
    [[[0.5, 0.5], [0.5, 0.5]]]
    """
    if method not in METHODS:
        raise ModelError(f"method must be one of {METHODS}, got {method!r}", key="method")
    gbt = _gambit()
    g = to_gambit(game)
    if method == "enumpoly":
        res = gbt.nash.enumpoly_solve(g, use_strategic=True)
    elif method == "logit":
        res = gbt.nash.logit_solve(g, use_strategic=True)
    elif method == "gnm":
        res = gbt.nash.gnm_solve(g)
    elif method == "enumpure":
        res = gbt.nash.enumpure_solve(g)
    else:
        if game.n_players != 2:
            raise ModelError("enummixed is for two-player games")
        res = gbt.nash.enummixed_solve(g, rational=True)
    tol = (1e-6 if max_regret is None else max_regret) * game.scale
    out = []
    for eq in res.equilibria:
        probs = tuple(
            tuple(Fraction(str(eq[p][s])) for s in p.strategies) for p in g.players
        )
        reg = float(game.regret([np.array(s, float) for s in probs]).max())
        if reg > tol:
            raise SolverError(f"Gambit ({method}) returned a profile with regret {reg:.3g} > {tol:.3g}")
        pay = tuple(Fraction(v) for v in game.expected_payoffs([np.array(s, float) for s in probs]))
        out.append(MixedEquilibrium(probs, pay, reg))
    return out


def gambit_pure_equilibria(game: Game) -> list[tuple[int, ...]]:
    """Pure equilibria by Gambit's ``enumpure`` (reference for tests and the benchmark)."""
    eqs = gambit_equilibria(game, "enumpure")
    return sorted(tuple(int(np.argmax(s)) for s in e.as_floats()) for e in eqs)
