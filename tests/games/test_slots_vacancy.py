import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from tavc_sched._errors import ModelError
from tavc_sched.games.congestion import count_game
from tavc_sched.games.pure import pure_equilibria
from tavc_sched.games.slots import (
    brute_force_allocations,
    decreasing,
    dp_allocation,
    equilibrium_allocations,
    frequencies_from_times,
    greedy_allocation,
    optimal_allocation,
    saturation,
    slot_report,
    slot_values,
    throughput,
)
from tavc_sched.games.vacancy import predict_vacancy

# Identical circuits, plausible interference: t[4] / t[3] = 75 / 66 = 1.136 > 1.1 (Eq. 10)
T = [[60, 62, 66, 75, 90, 110]] * 2
C = frequencies_from_times(T)
W = [2200, 2000]


def test_slot_values_by_hand():
    # c = n / t: 1/60, 2/62, 3/66; s[high, 3] = 2200 (3/66 - 2/62) = 29.0469...
    s = slot_values(C, W)
    assert s[0, 1] == pytest.approx(2200 / 60)
    assert s[0, 3] == pytest.approx(2200 * (3 / 66 - 2 / 62))
    assert s[1, 2] == pytest.approx(2000 * (2 / 62 - 1 / 60))
    assert decreasing(s)
    # T(3:3) = 2200 * 3/66 + 2000 * 3/66 = 4200 / 22
    assert throughput(C, W, (3, 3)) == pytest.approx(4200 / 22)


def test_paper_validation_setup_optimum_and_equilibrium_agree():
    r = slot_report(C, W, 6)
    assert r.optimum.counts == (3, 3) and [e.counts for e in r.equilibria] == [(3, 3)]
    assert r.price_of_anarchy == pytest.approx(1)


def test_saturation_by_hand():
    # slots of class 0: 1, 0.5, -0.1 -> saturated once 2 robots are on it
    s = slot_values(np.array([[0, 1.0, 1.5, 1.4], [0, 1.0, 1.9, 2.7]]))
    sat = saturation(s, (2, 1))
    assert sat.tasks == (True, False) and not sat.system and sat.first_negative == (3, None)
    assert saturation(s, (2, 3)).tasks == (True, False)  # class 1 has no unfilled slot left


def test_synergy_breaks_greedy_but_not_the_dp():
    # second robot on class 0 adds 2 > its first (1): greedy takes class 1's 1.5 first
    c = np.array([[0, 1.0, 3.0], [0, 1.5, 2.0]])
    assert not decreasing(slot_values(c))
    assert greedy_allocation(c, [1, 1], 2).counts == (1, 1)  # T = 2.5
    assert dp_allocation(c, [1, 1], 2).counts == (2, 0)      # T = 3
    assert optimal_allocation(c, [1, 1], 2).method == "dp"


def _random_c(draw, K, N, concave):
    """c[k, n] with integer slot increments; concave: increments non-increasing in n."""
    incs = np.array(draw(st.lists(st.integers(-3, 10), min_size=K * N, max_size=K * N)), float).reshape(K, N)
    if concave:
        incs = -np.sort(-incs, axis=1)
    c = np.zeros((K, N + 1))
    c[:, 1:] = np.cumsum(incs, axis=1)
    assume(np.all(c >= 0))
    return c


@settings(max_examples=60, deadline=None)
@given(K=st.integers(1, 4), N=st.integers(1, 6), idle=st.booleans(), data=st.data())
def test_greedy_equals_dp_when_slot_values_decrease(K, N, idle, data):
    c = _random_c(data.draw, K, N, concave=True)
    w = data.draw(st.lists(st.integers(1, 5), min_size=K, max_size=K))
    n = data.draw(st.integers(1, N))
    assert decreasing(slot_values(c, w))
    g = greedy_allocation(c, w, n, allow_idle=idle).throughput
    assert g == pytest.approx(dp_allocation(c, w, n, allow_idle=idle).throughput)


@settings(max_examples=60, deadline=None)
@given(K=st.integers(1, 4), N=st.integers(1, 6), idle=st.booleans(), data=st.data())
def test_dp_equals_brute_force(K, N, idle, data):
    c = _random_c(data.draw, K, N, concave=False)
    w = data.draw(st.lists(st.integers(1, 5), min_size=K, max_size=K))
    n = data.draw(st.integers(1, N))
    best = brute_force_allocations(c, w, n, allow_idle=idle)[0].throughput
    assert dp_allocation(c, w, n, allow_idle=idle).throughput == pytest.approx(best)


@settings(max_examples=30, deadline=None)
@given(K=st.integers(2, 3), N=st.integers(2, 5), data=st.data())
def test_count_equilibria_match_the_full_game(K, N, data):
    # oracle: build the N-player game of average rewards and count its pure equilibria
    c = _random_c(data.draw, K, N, concave=False)
    w = np.array(data.draw(st.lists(st.integers(1, 5), min_size=K, max_size=K)), float)
    f = np.zeros((K, N + 1))
    f[:, 1:] = w[:, None] * c[:, 1:] / np.arange(1, N + 1)
    g = count_game(f)
    from_game = sorted({g.class_counts(p) for p in pure_equilibria(g)})
    assert sorted(equilibrium_allocations(c, w, N)) == from_game


def test_equilibrium_can_be_worse_than_slot_optimum():
    # one per class: T = 4.9; but the robot alone on class 1 (1.9) gains by joining class 0
    # (average 4/2 = 2), so learners end at (2, 0) with T = 4: price of anarchy 4.9 / 4
    r = slot_report(np.array([[0, 3.0, 4.0], [0, 1.9, 2.0]]), [1, 1], 2)
    assert r.optimum.counts == (1, 1) and [e.counts for e in r.equilibria] == [(2, 0)]
    assert r.price_of_anarchy == pytest.approx(4.9 / 4)


def test_paper_breakdown_high_robot_creates_a_vacancy():
    v = predict_vacancy(C, W, (3, 3), 0)
    # freed s[high,3] = 2200 (3/66 - 2/62) = 29.05 > least occupied s[low,3] = 2000 (...) = 26.41
    assert v.freed_slot_value == pytest.approx(2200 * (3 / 66 - 2 / 62))
    assert v.least_occupied_slot_value == pytest.approx(2000 * (3 / 66 - 2 / 62))
    assert v.vacancy and v.after == (2, 3)
    assert v.optimal == (3, 2) and v.optimal_moves == [(1, 0)]
    assert v.equilibrium == (3, 2) and v.equilibrium_moves == [(1, 0)]
    assert v.throughput_optimal > v.throughput_after


def test_paper_breakdown_low_robot_creates_none():
    v = predict_vacancy(C, W, (3, 3), 1)
    assert not v.vacancy and v.after == (3, 2) and v.optimal_moves == [] and v.equilibrium_moves == []


def test_vacancy_chain_over_three_classes():
    # decreasing slots everywhere; removing from the most valuable class pulls a robot up
    # from the middle class, whose vacancy is filled from the bottom class
    t = [[10, 11, 13, 16, 20, 25]] * 3
    c = frequencies_from_times(t)
    w = [3.0, 2.0, 1.0]
    start = optimal_allocation(c, w, 6).counts
    v = predict_vacancy(c, w, start, 0)
    assert v.vacancy
    # predict_vacancy finds its target by brute force; check it with the independent DP
    assert v.throughput_optimal == pytest.approx(dp_allocation(c, w, 5).throughput)
    # replaying the moves from `after` reaches the target
    cur = list(v.after)
    for a, b in v.optimal_moves:
        cur[a] -= 1
        cur[b] += 1
    assert tuple(cur) == v.optimal
    # learners end at an equilibrium of the average-reward game, never above the optimum
    assert v.equilibrium in equilibrium_allocations(c, w, 5)
    assert v.throughput_equilibrium <= v.throughput_optimal + 1e-12


def test_bad_inputs():
    with pytest.raises(ModelError):
        slot_values(np.array([[1.0, 2.0]]))  # c[:, 0] must be 0
    with pytest.raises(ModelError):
        predict_vacancy(C, W, (0, 6), 0)


def test_heterogeneous_optimum_equals_dp_for_identical_robots():
    from tavc_sched.games.slots import heterogeneous_optimum

    # identical robots: reward game payoff w c[n] / n; total = sum_k w_k c[k, n_k] = T
    f = np.zeros((2, 7))
    f[:, 1:] = np.array(W, float)[:, None] * C[:, 1:] / np.arange(1, 7)
    prof, total = heterogeneous_optimum(count_game(f))
    assert total == pytest.approx(dp_allocation(C, W, 6).throughput)
    assert sorted(np.bincount(prof, minlength=2).tolist()) == [3, 3]
