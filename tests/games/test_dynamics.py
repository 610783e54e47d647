import numpy as np
import pytest
from games_helpers import TABLE5, TABLE6, random_game

from tavc_sched.games.dynamics import (
    by_counts,
    count_label,
    stationary_distribution,
    stochastically_stable,
    transition_matrix,
)
from tavc_sched.games.game import Game


@pytest.mark.parametrize("eps", [0.01, 0.1, 0.3, 0.49])
def test_table5_stationary_closed_form(eps):
    # b = pi(k1,k2) = pi(k2,k1). Balance at [k1,k1]: inflow 2 b eps/4 = outflow a (1 - eps/2)
    # -> a = b eps / (2 - eps). At [k2,k2]: inflow 2 b (1 - eps/2)/2 = outflow c eps/2
    # -> c = b (2 - eps) / eps.
    a_over_b = eps / (2 - eps)
    c_over_b = (2 - eps) / eps
    b = 1 / (a_over_b + 2 + c_over_b)
    pi = stationary_distribution(TABLE5, eps)
    assert pi == pytest.approx(np.array([[a_over_b * b, b], [b, c_over_b * b]]), rel=1e-9)
    assert pi[1, 1] > 0.5  # the paper: with eps < 0.5 most time is spent in [k2, k2]


def test_rows_are_stochastic_and_match_dense_eigenvector():
    rng = np.random.default_rng(3)
    for shape in [(2, 3), (3, 2, 2)]:
        g = random_game(rng, shape, values=3)
        P = transition_matrix(g, 0.2).toarray()
        assert np.allclose(P.sum(axis=1), 1)
        vals, vecs = np.linalg.eig(P.T)
        v = np.real(vecs[:, np.argmin(np.abs(vals - 1))])
        v /= v.sum()
        assert stationary_distribution(g, 0.2).ravel() == pytest.approx(v, abs=1e-10)


def test_stochastically_stable_profiles():
    ss = stochastically_stable(TABLE5)
    assert ss.stable == [(1, 1)]
    # two mistakes lead from [k2,k2] to [k1,k1], one to each off-diagonal cell
    assert ss.resistance.tolist() == [[2, 1], [1, 0]]
    ss6 = stochastically_stable(TABLE6)
    assert len(ss6.stable) == 4  # the closed cycle: all four profiles keep mass


def test_hl_notation():
    d = by_counts(TABLE5, stationary_distribution(TABLE5, 0.1))
    # eps = 0.1: a = 1/400, b = 19/400, c = 361/400
    assert d == pytest.approx({"2:0": 1 / 400, "1:1": 38 / 400, "0:2": 361 / 400})


def test_class_counts_and_count_labels():
    # three robots, strategies (high, low, idle) -> classes (0, 1, None)
    g = Game(np.zeros((3, 3, 3, 3)), strategy_classes=((0, 1, None),) * 3)
    assert g.n_classes == 2
    assert g.class_counts((0, 2, 0)) == (2, 0) and g.class_counts((2, 2, 2)) == (0, 0)
    assert count_label(g, (1, 0, 1)) == "1:2"
    # without a class map strategy indices are the classes, up to the widest player
    h = Game(np.zeros((2, 2, 3)))
    assert h.class_counts((0, 2)) is None and h.n_classes is None
    assert count_label(h, (0, 2)) == "1:0:1" and count_label(TABLE5, (1, 1)) == "0:2"


def test_dominant_strategy_is_the_only_stable_profile_far_from_the_rest():
    # Six identical robots; class 1 pays +1/n, class 0 pays -1/n (a negative class value,
    # which model files may declare): class 1 is strictly dominant, so as eps -> 0 the
    # chain sits in (1,...,1) and every other profile has mass O(eps^r), r >= 1. Profiles
    # five mistakes away have masses around eps^5 = 1e-20 at eps = 1e-4, below the linear
    # solve's accuracy; the slope between two such noise values once made
    # (0, 0, 0, 0, 0, 1) look "stable".
    from tavc_sched.games.congestion import count_game

    n = np.arange(7, dtype=float)
    f = np.zeros((2, 7))
    f[0, 1:] = -1 / n[1:]
    f[1, 1:] = 1 / n[1:]
    g = count_game(f)
    ss = stochastically_stable(g)
    assert ss.stable == [(1,) * 6]
    assert ss.limit == {(1,) * 6: 1.0}
    # one mistake away: measured resistance 1; unmeasurable masses are marked -1
    assert ss.resistance[(0, 1, 1, 1, 1, 1)] == 1
    assert ss.resistance[(0, 0, 0, 0, 0, 1)] in (-1, 5)
