"""Branch and price for R||ΣwC against independent oracles (brute force, enumeration, MILP)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sched_oracles import (
    BRANCHING_SEEDS,
    SEEDS,
    branching_instance,
    brute_force_classical,
    random_unrelated,
)

from tavc_sched._errors import ModelError, TooLargeError
from tavc_sched.scheduling.instances import random_twct_problem
from tavc_sched.scheduling.reductions import identical_problem, unrelated_problem
from tavc_sched.scheduling.semantics import evaluate
from tavc_sched.scheduling.solvers import solve
from tavc_sched.scheduling.solvers._common import CLASSICAL_CLASS, Limits
from tavc_sched.scheduling.solvers.branch_price import solve_branch_price
from tavc_sched.scheduling.solvers.branch_price.heuristic import greedy_restricted, local_search
from tavc_sched.scheduling.solvers.branch_price.pricing import price
from tavc_sched.scheduling.solvers.branch_price.solver import _BranchPrice
from tavc_sched.scheduling.solvers.enumerate import assignment_costs, pair_costs


def check(prob, expected):
    r = solve(prob, "branch_price")
    assert r.status == "optimal" and r.solver == "branch_price"
    assert r.objective == pytest.approx(expected) and r.best_bound == pytest.approx(expected)
    assert r.schedule_class == CLASSICAL_CLASS
    assert evaluate(prob, r.schedule).objective == pytest.approx(expected)


def test_hand_derived_two_machine_instance():
    # R2, jobs (p on M1, p on M2; w): J1 (1, 4; 3), J2 (2, 2; 1), J3 (4, 1; 2).
    # J1 on M1 and J3 on M2 (each 4x slower elsewhere); J2 after J1 on M1 (C = 1 + 2 = 3)
    # or after J3 on M2 (C = 3): 3*1 + 2*1 + 1*3 = 8 either way; J2 first on M1 costs
    # 1*2 + 3*3 + 2*1 = 13, so OPT = 8 (a tie between two optimal schedules).
    check(unrelated_problem([[1.0, 4.0], [2.0, 2.0], [4.0, 1.0]], [3.0, 1.0, 2.0]), 8.0)


def test_hand_derived_identical_jobs():
    # P2, three jobs p = 1, w = 1: two on one machine (C = 1, 2) and one on the other
    # (C = 1) cost 1 + 2 + 1 = 4; all three on one machine cost 1 + 2 + 3 = 6. OPT = 4.
    check(identical_problem([1.0, 1.0, 1.0], [1.0, 1.0, 1.0], m=2), 4.0)


@settings(max_examples=25, deadline=None)
@given(seed=SEEDS, n=st.integers(1, 6), m=st.integers(1, 3))
def test_matches_brute_force(seed, n, m):
    p, w = random_unrelated(np.random.default_rng(seed), n, m)
    check(unrelated_problem(p, w), brute_force_classical(p, w))


@settings(max_examples=10, deadline=None)
@given(seed=SEEDS, n=st.integers(2, 6))
def test_ties_and_equal_weights_match_brute_force(seed, n):
    # Small integer ranges make many equal ratios p/w (Smith's ties) and equal weights.
    rng = np.random.default_rng(seed)
    p = rng.integers(1, 4, (n, 2)).astype(float)
    w = rng.integers(1, 3, n).astype(float)
    check(unrelated_problem(p, w), brute_force_classical(p, w))
    check(unrelated_problem(p, np.full(n, 2.0)), brute_force_classical(p, np.full(n, 2.0)))


@settings(max_examples=8, deadline=None)
@given(seed=SEEDS, n=st.integers(2, 7))
def test_identical_machines_and_fractional_data(seed, n):
    rng = np.random.default_rng(seed)
    work = rng.integers(1, 20, n) / 4.0  # quarter units: the DP scales time by 100
    w = rng.uniform(0.5, 3.0, n)  # real weights: no rounding of bounds
    prob = identical_problem(work, w, m=3)
    check(prob, brute_force_classical(prob.processing_matrix(), prob.weights))


@pytest.mark.parametrize("seed", range(4))
def test_matches_enumeration_and_milp_on_medium_instances(seed):
    # 3 x 10: too large for brute force, quick for both other exact solvers.
    prob = random_twct_problem(np.random.default_rng(seed), 10, 3)
    expected = solve(prob, "enumerate").objective
    assert solve(prob, "milp").objective == pytest.approx(expected)
    check(prob, expected)


def test_lagrangian_and_lp_bound_below_optimum():
    # The root bound (column generation, no branching) is at most the optimum, and on
    # these instances it is tight to within a few per cent.
    for seed in range(3):
        prob = random_twct_problem(np.random.default_rng(seed), 9, 3)
        opt = solve(prob, "enumerate").objective
        p, w = prob.processing_matrix(), prob.weights
        search = _BranchPrice(p, w, p.astype(np.int64), 1.0, Limits())
        search.best = np.inf  # no incumbent: nothing may be pruned, the bound is pure
        lb, _ = search.solve_node(np.ones(p.shape, dtype=bool), -np.inf)
        assert lb <= opt + 1e-6
        assert lb >= 0.9 * opt


def test_pricing_dp_against_enumerating_subsets():
    rng = np.random.default_rng(3)
    n, m = 6, 2
    p = rng.integers(1, 6, (n, m))
    w = rng.integers(1, 5, n).astype(float)
    pi = rng.uniform(0, 30, n)
    order = np.stack([np.lexsort((np.arange(n), p[:, j] / w)) for j in range(m)])
    allowed = np.ones((n, m), dtype=bool)
    allowed[2, 1] = False
    cols, mach, value, best = price(p, w, order, allowed, pi, 1.0, 64)
    for j in range(m):
        # Every subset on j in Smith's order; the DP's best must equal the true minimum.
        true = 0.0
        for mask in range(1 << n):
            jobs = [int(i) for i in order[j] if mask >> i & 1]
            if any(not allowed[i, j] for i in jobs):
                continue
            c = np.cumsum(p[jobs, j])
            true = min(true, float(w[jobs] @ c - pi[jobs].sum()))
        assert best[j] == pytest.approx(true)
        for k in np.flatnonzero(mach == j):
            jobs = [int(i) for i in order[j] if cols[k, i]]
            assert value[k] == pytest.approx(float(w[jobs] @ np.cumsum(p[jobs, j]) - pi[jobs].sum()))
            assert allowed[jobs, j].all()


def test_local_search_respects_allowed_and_never_worsens():
    p, w = random_unrelated(np.random.default_rng(8), 12, 3)
    pc = pair_costs(p, w)
    allowed = np.random.default_rng(1).random((12, 3)) < 0.7
    allowed[np.arange(12), np.arange(12) % 3] = True
    start = greedy_restricted(p, w, pc, allowed)
    out = local_search(p, w, pc, start, allowed)
    assert allowed[np.arange(12), out].all()
    cost = assignment_costs(p, w, np.stack([start, out]))
    assert cost[1] <= cost[0] + 1e-9


def test_time_limit_returns_incumbent_bound_and_gap():
    prob = random_twct_problem(np.random.default_rng(0), 40, 4)
    r = solve_branch_price(prob, time_limit=1e-4)
    assert r.status == "time_limit"
    assert r.schedule is not None
    assert evaluate(prob, r.schedule).objective == pytest.approx(r.objective)
    assert 0.0 <= r.best_bound <= r.objective and 0.0 <= r.gap <= 1.0
    full = solve_branch_price(prob)
    assert full.status == "optimal"
    assert r.best_bound <= full.objective + 1e-6 <= r.objective + 1e-6


def test_node_limit_and_refusals():
    prob = random_twct_problem(np.random.default_rng(2), 12, 3)
    r = solve_branch_price(prob, node_limit=1)
    assert r.status in ("node_limit", "optimal") and r.nodes <= 1
    with pytest.raises(TooLargeError, match="DP cells"):
        solve_branch_price(unrelated_problem(np.full((60, 4), 10**5), np.arange(1.0, 61.0)))
    with pytest.raises(ModelError, match="multiples of 0.001"):
        solve_branch_price(unrelated_problem(np.full((3, 2), 1 / 3), [1.0, 2.0, 3.0]))


@pytest.mark.parametrize("seed", BRANCHING_SEEDS)
def test_branching_without_heuristics_matches_enumeration(seed):
    # Seeds (found by search) whose root LP is fractional: with the heuristics off, the
    # optimum can only come from branching down to an integral LP.
    prob = branching_instance(seed)
    expected = solve(prob, "enumerate").objective
    r = solve_branch_price(prob, heuristics=False)
    assert r.nodes > 1 and r.status == "optimal"
    assert r.objective == pytest.approx(expected)
