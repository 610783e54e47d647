"""Shared games for the games tests (the paper's Tables 5 and 6 and random games)."""

from __future__ import annotations

import itertools

import numpy as np

from tavc_sched.games.game import Game

# Paper Table 5, entries g1/g2 (processing times, costs): rows m1's class, columns m2's.
TABLE5 = Game.from_bimatrix([[3, 5], [2, 4]], [[3, 2], [5, 4]], maximize=False)
# Paper Table 6.
TABLE6 = Game.from_bimatrix([[2, 4], [4, 2]], [[2, 1], [1, 2]], maximize=False)


def random_game(rng: np.random.Generator, shape: tuple[int, ...], *, values: int | None = None,
                maximize: bool = True) -> Game:
    """Random game; with ``values`` integer payoffs in 0..values-1 (small ranges make ties)."""
    n = len(shape)
    if values is None:
        pay = rng.normal(size=(n, *shape))
    else:
        pay = rng.integers(0, values, size=(n, *shape)).astype(float)
    return Game(pay, maximize)


def naive_pure_equilibria(game: Game) -> list[tuple[int, ...]]:
    """Oracle: check every profile and every unilateral deviation with Python loops."""
    out = []
    for prof in itertools.product(*(range(s) for s in game.shape)):
        ok = True
        for i, s_i in enumerate(game.shape):
            here = game.payoffs[(i, *prof)]
            for b in range(s_i):
                dev = list(prof)
                dev[i] = b
                there = game.payoffs[(i, *dev)]
                if (there > here) if game.maximize else (there < here):
                    ok = False
        if ok:
            out.append(prof)
    return out

#: Why the Gambit oracle tests skip when pygambit is absent.
GAMBIT_MISSING = (
    "pygambit is not installed: the Gambit oracle tests need the optional extra "
    "(pip install '.[gambit]'; CI installs it)"
)
