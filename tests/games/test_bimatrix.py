import warnings
from fractions import Fraction

import numpy as np
import pytest
from games_helpers import GAMBIT_MISSING, TABLE5, TABLE6, random_game

from tavc_sched._errors import ModelError, TooLargeError
from tavc_sched.games.bimatrix import all_equilibria
from tavc_sched.games.congestion import count_game
from tavc_sched.games.game import Game
from tavc_sched.games.pure import pure_equilibria

F = Fraction


def _ours(g):
    return {e.strategies for e in all_equilibria(g).extreme}


def _gambit(g):
    gbt = pytest.importorskip("pygambit", reason=GAMBIT_MISSING)
    gg = gbt.Game.from_arrays(*[g.utilities[i] for i in range(2)])
    res = gbt.nash.enummixed_solve(gg, rational=True)
    # set(): Gambit lists a degenerate equilibrium once per basis that reaches it
    return {tuple(tuple(F(str(e[p][s])) for s in p.strategies) for p in gg.players) for e in res.equilibria}


def test_table6_mixed_equilibrium_half_half():
    # m1 indifferent when m2 plays y: 2y + 4(1-y) = 4y + 2(1-y) -> y = 1/2; same for m2.
    res = all_equilibria(TABLE6)
    assert [e.strategies for e in res.extreme] == [((F(1, 2), F(1, 2)), (F(1, 2), F(1, 2)))]
    # expected times: m1 2*1/2 + 4*1/2 = 3, m2 2*1/2 + 1*1/2 = 3/2
    assert res.extreme[0].payoffs == (F(3), F(3, 2))
    assert not res.degenerate and not res.has_continuum


def test_table5_only_the_dominant_strategy_equilibrium():
    res = all_equilibria(TABLE5)
    assert [e.strategies for e in res.extreme] == [((F(0), F(1)), (F(0), F(1)))]


def test_continuum_reported_with_extreme_points():
    # Row 0 always pays 1; the column player is indifferent when row plays 0, so
    # (row 0, any column mix) is a segment of equilibria; likewise (any row mix, column 0).
    g = Game.from_bimatrix([[1, 1], [1, 0]], [[1, 1], [1, 0]])
    res = all_equilibria(g)
    assert res.degenerate and res.has_continuum
    assert _ours(g) == {((F(1), F(0)), (F(1), F(0))), ((F(1), F(0)), (F(0), F(1))), ((F(0), F(1)), (F(1), F(0)))}
    segments = {(s.row, s.column) for s in res.nash_sets}
    assert (((F(1), F(0)),), ((F(0), F(1)), (F(1), F(0)))) in segments


def test_identical_robots_tie_exactly():
    # Two identical robots, two circuits with times 60 (alone) and 66 (together): the
    # game is symmetric; equilibria: one robot per circuit (2 ways) and 50/50 mixing.
    f = np.zeros((2, 3))
    f[:, 1:] = 1 / np.array([60.0, 66.0])
    res = all_equilibria(count_game(f))
    assert {e.strategies for e in res.extreme} == {
        ((F(1), F(0)), (F(0), F(1))), ((F(0), F(1)), (F(1), F(0))), ((F(1, 2), F(1, 2)), (F(1, 2), F(1, 2)))
    }


@pytest.mark.parametrize("shape", [(2, 2), (2, 3), (3, 3), (3, 4)])
def test_matches_pygambit_on_random_and_degenerate_games(shape):
    rng = np.random.default_rng(sum(shape))
    for values in (None, 2, 3):
        for maximize in (True, False):
            for _ in range(6):
                g = random_game(rng, shape, values=values, maximize=maximize)
                if values is None:  # Gambit reads floats as decimals; use rationals
                    g = g.with_payoffs(np.round(g.payoffs * 8))
                assert _ours(g) == _gambit(g)


def test_pure_extreme_equilibria_are_the_pure_equilibria():
    rng = np.random.default_rng(4)
    for _ in range(30):
        g = random_game(rng, (3, 3), values=3)
        pure = {e for e in all_equilibria(g).extreme if e.is_pure()}
        assert sorted(tuple(int(np.argmax(s)) for s in e.strategies) for e in pure) == pure_equilibria(g)


def test_regret_of_every_reported_equilibrium_is_zero():
    # Recomputed here from the payoff matrices, in exact rationals (a float is one): for
    # each player, best pure reply's expected payoff minus the equilibrium payoff.
    rng = np.random.default_rng(9)
    for _ in range(20):
        g = random_game(rng, (3, 3))  # rewards: higher is better
        a = [[F(v) for v in row] for row in g.payoffs[0].tolist()]
        b = [[F(v) for v in row] for row in g.payoffs[1].tolist()]
        for e in all_equilibria(g, exact=True).extreme:
            x, y = e.strategies
            row_replies = [sum(a[i][j] * y[j] for j in range(3)) for i in range(3)]
            col_replies = [sum(x[i] * b[i][j] for i in range(3)) for j in range(3)]
            pay_a = sum(x[i] * row_replies[i] for i in range(3))
            pay_b = sum(y[j] * col_replies[j] for j in range(3))
            assert max(row_replies) - pay_a == 0 and max(col_replies) - pay_b == 0
            assert e.payoffs == (pay_a, pay_b)


def _nashpy(method, a, b):
    nash = pytest.importorskip("nashpy")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return list(getattr(nash.Game(a, b), method)())


def _same(theirs, ours, tol=1e-7):
    """Each equilibrium of one list is close to one of the other, and vice versa."""
    ours = [tuple(np.array(s, float) for s in e.strategies) for e in ours]
    def has(lst, e):
        return any(all(np.allclose(x, y, atol=tol) for x, y in zip(e, f, strict=True)) for f in lst)
    return all(has(ours, e) for e in theirs) and all(has(theirs, e) for e in ours)


def test_nashpy_vertex_enumeration_agrees_on_nondegenerate_games():
    rng = np.random.default_rng(12)
    for _ in range(10):
        g = random_game(rng, (3, 3))
        ours = all_equilibria(g)
        assert not ours.degenerate
        assert _same(_nashpy("vertex_enumeration", g.payoffs[0], g.payoffs[1]), ours.extreme)


def test_nashpy_support_enumeration_misses_equilibria():
    # (a) nondegenerate float game (seed 12, 7th draw): nashpy's exact float test drops
    # the mixed equilibrium; we, nashpy's vertex enumeration and regret agree it exists.
    rng = np.random.default_rng(12)
    for _ in range(7):
        g = random_game(rng, (3, 3))
    ours = all_equilibria(g).extreme
    assert len(ours) == 3 and all(e.regret < 1e-9 for e in ours)
    assert len(_nashpy("support_enumeration", g.payoffs[0], g.payoffs[1])) == 2
    # (b) degenerate integer game: support pairs of different sizes are never tried.
    a = np.array([[1, 1, 2], [2, 1, 0]])
    b = np.array([[2, 1, 2], [1, 1, 0]])
    g = Game.from_bimatrix(a, b)
    assert _ours(g) == _gambit(g)
    assert len(_nashpy("support_enumeration", a, b)) < len(_ours(g))


def test_refusals():
    with pytest.raises(ModelError):
        all_equilibria(Game(np.zeros((3, 2, 2, 2))))
    with pytest.raises(TooLargeError):
        all_equilibria(Game(np.zeros((2, 12, 12))), max_bases=1000)
