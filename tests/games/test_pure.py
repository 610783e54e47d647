import numpy as np
import pytest
from games_helpers import GAMBIT_MISSING, TABLE5, TABLE6, naive_pure_equilibria, random_game

from tavc_sched._errors import ModelError
from tavc_sched.games.game import Game
from tavc_sched.games.pure import pure_equilibria, pure_regret


def test_table5_unique_equilibrium_k2_k2():
    # [k1,k1]: m1 defects to k2, 2 < 3. [k2,k2]: going to k1 costs 5 > 4. Off-diagonals:
    # the robot alone on k1 (time 5) prefers k2 (time 4). So only [k2, k2].
    assert pure_equilibria(TABLE5) == [(1, 1)]


def test_table6_has_no_pure_equilibrium():
    # m1 (rows) wants company (2 < 4), m2 wants to be alone (1 < 2): every cell has a mover.
    assert pure_equilibria(TABLE6) == []


def test_epsilon_equilibria():
    # every defection in Table 5 saves exactly 1 time unit
    assert pure_equilibria(TABLE5, epsilon=0.99) == [(1, 1)]
    assert len(pure_equilibria(TABLE5, epsilon=1.0)) == 4


def test_regret_matches_hand_values():
    # (k1,k2): m1 costs 5, could have 4 -> regret 1; m2 costs 2, best -> 0.
    assert pure_regret(TABLE5).tolist() == [[1, 1], [1, 0]]


@pytest.mark.parametrize("shape", [(2, 2), (3, 2), (2, 3, 2), (3, 3, 3), (2, 2, 2, 2)])
@pytest.mark.parametrize("values", [None, 2, 3])
def test_matches_naive_oracle_on_random_games(shape, values):
    rng = np.random.default_rng(hash((shape, values)) % 2**32)
    for maximize in (True, False):
        for _ in range(5):
            g = random_game(rng, shape, values=values, maximize=maximize)
            assert pure_equilibria(g) == naive_pure_equilibria(g)


def test_matches_pygambit_enumpure():
    gbt = pytest.importorskip("pygambit", reason=GAMBIT_MISSING)
    rng = np.random.default_rng(5)
    for shape in [(3, 3), (2, 2, 3), (2, 2, 2, 2)]:
        for _ in range(4):
            g = random_game(rng, shape, values=3)
            gg = gbt.Game.from_arrays(*[g.payoffs[i] for i in range(g.n_players)])
            ref = sorted(
                tuple(int(np.argmax([float(e[p][s]) for s in p.strategies])) for p in gg.players)
                for e in gbt.nash.enumpure_solve(gg).equilibria
            )
            assert pure_equilibria(g) == ref


def test_bad_tensor_is_a_model_error():
    with pytest.raises(ModelError):
        Game(np.zeros((3, 2, 2)))
    with pytest.raises(ModelError):
        Game(np.full((1, 2), np.nan))


def test_game_copies_and_freezes_its_payoffs():
    a = np.zeros((2, 2, 2))
    g = Game(a)
    a[0, 0, 0] = 5.0  # the caller's array stays writable and does not change the game
    assert g.payoffs[0, 0, 0] == 0 and not g.payoffs.flags.writeable
