import numpy as np
import pytest

from tavc_sched.games.congestion import count_game
from tavc_sched.games.game import Game
from tavc_sched.games.pure import pure_equilibria
from tavc_sched.games.rewards import design_rewards, eq10, eq11, ratio_range

T = np.array([60, 62, 66, 75, 90, 110.0])


def _rate_game(times=T, n=6):
    f = np.zeros((2, n + 1))
    f[:, 1:] = 1 / times[:n]
    return count_game(f)


def test_eq10_eq11_by_hand():
    # r[x,4] = 2200/75 = 29.33 < r[y,3] = 2000/66 = 30.30 for the worst pair (x high, y low)
    checks = eq10([T, T], [2200, 2000])
    assert all(c.holds for c in checks)
    worst = next(c for c in checks if c.name == "r[0,4] < r[1,3]")
    assert worst.lhs == pytest.approx(2200 / 75) and worst.rhs == pytest.approx(2000 / 66)
    # with t[4] / t[3] = 72 / 66 = 1.09 < 1.1 the high circuit attracts a fourth robot
    assert not all(c.holds for c in eq10([[60, 62, 66, 72]] * 2, [2200, 2000]))
    # Eq. 11: third on high 2200/66 beats third on low 2000/66
    assert [c.holds for c in eq11([T, T], [2200, 2000])] == [True]


def test_ratio_range_closed_form():
    # 3:3 is an equilibrium iff w_h/t3 >= w_l/t4 and w_l/t3 >= w_h/t4, i.e. t3/t4 <= w_h/w_l <= t4/t3
    lo, hi = ratio_range(_rate_game(), (0, 0, 0, 1, 1, 1))
    assert lo == pytest.approx(66 / 75, rel=1e-7) and hi == pytest.approx(75 / 66, rel=1e-7)
    assert lo < 1.1 < hi  # the paper's w1 / w2 = 2200 / 2000 works


def test_margin_design_makes_target_a_strict_equilibrium():
    g = _rate_game()
    d = design_rewards(g, (0, 0, 0, 1, 1, 1))
    assert d.strict and d.values.sum() == pytest.approx(1)
    # symmetric times -> equal values maximise the margin: min(w/66 - w/75) with w = 1/2
    assert d.values == pytest.approx([0.5, 0.5], abs=1e-7)
    assert d.margin == pytest.approx(0.5 / 66 - 0.5 / 75, rel=1e-6)


def _valued(rate_game, w):
    """The reward game with class values w: each robot's rate 1 / t times its class's value."""
    return rate_game.with_payoffs(rate_game.payoffs * np.asarray(w)[np.indices(rate_game.shape)])


def test_margin_design_on_different_circuits_is_checked_by_the_game():
    # Two robots, a fast circuit 0 (times 1 alone, 2 together) and a slow circuit 1 (4, 5).
    # Target: one robot on each, (0, 1). Staying gains, per robot:
    #   robot on 0: w0 / 1 - w1 / 5        robot on 1: w1 / 4 - w0 / 2
    # Equal values (1/2, 1/2): the second is 1/8 - 1/4 < 0, the slow robot joins the fast
    # circuit, so the target is no equilibrium. The margin LP (w0 + w1 = 1) equalises the two
    # gains: w0 - w1/5 = w1/4 - w0/2 -> 1.5 w0 = 0.45 w1 -> w0 = 3/13, w1 = 10/13, and the
    # margin is 3/13 - 2/13 = 1/13 > 0 (strict).
    times = np.array([[1.0, 2.0], [4.0, 5.0]])
    f = np.zeros((2, 3))
    f[:, 1:] = 1 / times
    g = count_game(f)
    d = design_rewards(g, (0, 1))
    assert d.strict
    assert d.values == pytest.approx([3 / 13, 10 / 13], abs=1e-6)
    assert d.margin == pytest.approx(1 / 13, abs=1e-6)
    assert (0, 1) in pure_equilibria(_valued(g, d.values))
    assert (0, 1) not in pure_equilibria(_valued(g, [0.5, 0.5]))


def test_cheapest_design_has_unit_margin():
    d = design_rewards(_rate_game(), (0, 0, 0, 1, 1, 1), "cheapest")
    assert d.gains.min() == pytest.approx(1, rel=1e-6)
    # hand: w/66 - w/75 >= 1 with w_h = w_l = w -> w = 1 / (1/66 - 1/75) = 550
    assert d.values == pytest.approx([550, 550], rel=1e-6)


def _table6_like(alone_m1: float) -> Game:
    # times: m1 alone alone_m1, together 2; m2 alone 1, together 2 (rates = 1 / time)
    times = np.array([[[2, alone_m1], [alone_m1, 2]], [[2, 1], [1, 2]]], float)
    return Game(1 / times, True, (), (), ((0, 1), (0, 1)))


def test_knife_edge_and_infeasible_targets():
    # target [k1, k2] in Table 6: m1 needs w1/4 >= w2/2, m2 needs w2/1 >= w1/2 -> w1 = 2 w2 only
    d = design_rewards(_table6_like(4.0), (0, 1))
    assert d.feasible and not d.strict and d.margin == pytest.approx(0, abs=1e-9)
    lo, hi = ratio_range(_table6_like(4.0), (0, 1))
    assert lo == pytest.approx(2) and hi == pytest.approx(2)
    # m1 alone takes 5: w1 >= 2.5 w2 and w1 <= 2 w2 -> impossible
    d = design_rewards(_table6_like(5.0), (0, 1))
    assert not d.feasible and d.margin < 0
    assert ratio_range(_table6_like(5.0), (0, 1)) is None
    assert not design_rewards(_table6_like(5.0), (0, 1), "cheapest").feasible
