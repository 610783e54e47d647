"""Classical P/Q/R||ΣwC solvers against hand-derived optima and brute force."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sched_oracles import SEEDS, brute_force_classical, random_unrelated

from tavc_sched._errors import ModelError, TooLargeError
from tavc_sched.model import load_problem, model_path
from tavc_sched.scheduling.reductions import identical_problem, unrelated_problem
from tavc_sched.scheduling.semantics import evaluate
from tavc_sched.scheduling.solvers import choose_solver, solve
from tavc_sched.scheduling.solvers.enumerate import assignment_costs, solve_enumerate


@settings(max_examples=40, deadline=None)
@given(p=st.lists(st.integers(1, 30), min_size=1, max_size=6), data=st.data())
def test_wspt_beats_every_permutation(p, data):
    w = data.draw(st.lists(st.integers(1, 9), min_size=len(p), max_size=len(p)))
    prob = identical_problem([float(x) for x in p], [float(x) for x in w], m=1)
    best = min(
        sum(w[i] * c for i, c in zip(order, np.cumsum([p[i] for i in order]), strict=True))
        for order in itertools.permutations(range(len(p)))
    )
    r = solve(prob, "wspt")
    assert r.status == "optimal" and r.objective == pytest.approx(best)
    assert evaluate(prob, r.schedule).objective == pytest.approx(r.objective)


def test_hand_derived_two_machine_instance():
    # R2, jobs (p on M1, p on M2; w): J1 (1, 4; 3), J2 (2, 2; 1), J3 (4, 1; 2).
    # J1 must go to M1 and J3 to M2 (each is 4x slower elsewhere). J2 then costs
    #   on M1 after J1 (ratios 1/3 < 2/1): C = 1 + 2 = 3  -> 3*1 + 1*3 + 2*1 = 8;
    #   on M2 after J3 (ratios 1/2 < 2/1): C = 1 + 2 = 3  -> 3*1 + 2*1 + 1*3 = 8.
    # Anything else is worse (e.g. J2 first on M1: 1*2 + 3*3 + 2*1 = 13), so OPT = 8.
    prob = unrelated_problem([[1.0, 4.0], [2.0, 2.0], [4.0, 1.0]], [3.0, 1.0, 2.0])
    for name in ("enumerate", "milp"):
        r = solve(prob, name)
        assert (r.objective, r.status, r.solver) == (8.0, "optimal", name)
    assert brute_force_classical(prob.processing_matrix(), prob.weights) == 8.0


@settings(max_examples=15, deadline=None)
@given(seed=SEEDS, n=st.integers(1, 6), m=st.integers(1, 3))
def test_enumeration_and_milp_match_brute_force(seed, n, m):
    p, w = random_unrelated(np.random.default_rng(seed), n, m)
    prob = unrelated_problem(p, w)
    expected = brute_force_classical(p, w)
    # The B&B treats the classical instance like any other; its class contains the WSPT
    # optimum, so it must agree too.
    for name in ("enumerate", "milp", "bnb"):
        r = solve(prob, name)
        assert r.status == "optimal"
        assert r.objective == pytest.approx(expected)
        assert r.best_bound == pytest.approx(expected)
        assert evaluate(prob, r.schedule).objective == pytest.approx(expected)


@settings(max_examples=10, deadline=None)
@given(seed=SEEDS, n=st.integers(2, 6))
def test_identical_machine_symmetry_breaking_keeps_optimum(seed, n):
    rng = np.random.default_rng(seed)
    prob = identical_problem(
        rng.integers(1, 20, n).astype(float), rng.integers(1, 6, n).astype(float), m=3
    )
    expected = brute_force_classical(prob.processing_matrix(), prob.weights)
    assert solve(prob, "enumerate").objective == pytest.approx(expected)
    assert solve(prob, "milp").objective == pytest.approx(expected)


@settings(max_examples=15, deadline=None)
@given(seed=SEEDS, n=st.integers(1, 6), m=st.integers(1, 3))
def test_assignment_solver_matches_brute_force_for_unit_weights(seed, n, m):
    p, _ = random_unrelated(np.random.default_rng(seed), n, m)
    prob = unrelated_problem(p)
    r = solve(prob, "assignment")
    assert r.objective == pytest.approx(brute_force_classical(p, np.ones(n)))
    assert evaluate(prob, r.schedule).objective == pytest.approx(r.objective)


def test_larger_enumeration_agrees_with_milp():
    # Too big for brute force (3^9 assignments x orders), small for both exact solvers.
    p, w = random_unrelated(np.random.default_rng(7), 9, 3)
    prob = unrelated_problem(p, w)
    assert solve(prob, "enumerate").objective == pytest.approx(solve(prob, "milp").objective)


def test_assignment_costs_vectorised_matches_python():
    p, w = random_unrelated(np.random.default_rng(3), 5, 2)
    x = np.array(list(itertools.product(range(2), repeat=5)))
    costs = assignment_costs(p, w, x)
    for row, c in zip(x, costs, strict=True):
        total = 0.0
        for j in range(2):
            jobs = sorted(np.flatnonzero(row == j), key=lambda i: p[i, j] / w[i])
            total += float(w[jobs] @ np.cumsum(p[jobs, j]))
        assert c == pytest.approx(total)


def test_shipped_classical_models():
    # classical_r.toml and p2_wspt.toml: auto, enumeration and MILP agree with brute force.
    for name in ("classical_r", "p2_wspt"):
        prob = load_problem(model_path(f"teaching/{name}.toml"))
        expected = brute_force_classical(prob.processing_matrix(), prob.weights)
        assert solve(prob).objective == pytest.approx(expected)
        assert solve(prob, "milp").objective == pytest.approx(expected)


def test_auto_choice():
    assert choose_solver(identical_problem([1.0, 2.0], [1.0, 3.0], m=1)) == "wspt"
    assert choose_solver(unrelated_problem(np.ones((5, 3)))) == "assignment"
    assert choose_solver(unrelated_problem(np.ones((5, 3)), np.arange(1.0, 6.0))) == "enumerate"
    assert (
        choose_solver(unrelated_problem(np.ones((30, 4)), np.arange(1.0, 31.0))) == "branch_price"
    )
    # Times that are not multiples of 0.001 cannot index the pricing DP.
    thirds = unrelated_problem(np.full((30, 4), 1 / 3), np.arange(1.0, 31.0))
    assert choose_solver(thirds) == "enumerate+milp"


def test_auto_with_a_limit_takes_branch_price_beyond_its_refusal_size(monkeypatch):
    # The refusal size guards unlimited runs only: with a time limit, "auto" must run
    # branch and price however large its DP (it was the reason 16 x 200 and 20 x 200
    # benchmark instances ran enumeration and ended with 7-11 % gaps). A refusal size of
    # 10 cells makes a 4 x 12 instance "too large"; the MILP gives the optimum.
    # (The solver module first: its own refusal default is bound when it is imported.)
    from tavc_sched.scheduling.solvers.branch_price import sizes, solver  # noqa: F401

    monkeypatch.setattr(sizes, "DEFAULT_MAX_CELLS", 10)
    p, w = random_unrelated(np.random.default_rng(8), 12, 4)
    prob = unrelated_problem(p, w)
    assert choose_solver(prob) == "enumerate+milp"
    assert choose_solver(prob, limited=True) == "branch_price"
    r = solve(prob, time_limit=60)
    assert (r.solver, r.status) == ("branch_price", "optimal")
    assert r.objective == pytest.approx(solve(prob, "milp").objective)
    assert solve(prob).solver in ("enumerate", "enumerate+milp")


def test_auto_portfolio_proves_a_large_instance():
    # 5^13 = 1.2e9 assignments: beyond plain enumeration's refusal limit, so auto runs
    # enumeration on a node budget (then the MILP if needed); the MILP confirms.
    p, w = random_unrelated(np.random.default_rng(4), 13, 5)
    prob = unrelated_problem(p, w)
    with pytest.raises(TooLargeError):
        solve_enumerate(prob)
    r = solve(prob)
    assert r.solver in ("branch_price", "enumerate", "enumerate+milp") and r.status == "optimal"
    assert r.objective == pytest.approx(solve(prob, "milp").objective)


def test_limits_give_valid_bounds():
    p, w = random_unrelated(np.random.default_rng(11), 14, 3)
    prob = unrelated_problem(p, w)
    opt = solve(prob, "enumerate").objective
    r = solve(prob, "enumerate", node_limit=3)
    assert r.status == "node_limit" and r.nodes >= 3
    assert r.best_bound <= opt + 1e-9 <= r.objective + 1e-9
    assert evaluate(prob, r.schedule).objective == pytest.approx(r.objective)
    r = solve(prob, "milp", node_limit=1)
    assert r.status in ("optimal", "node_limit")
    assert r.best_bound <= opt + 1e-6 <= r.objective + 1e-6


def test_milp_time_limit_reports_a_valid_bound():
    p, w = random_unrelated(np.random.default_rng(5), 20, 4)
    prob = unrelated_problem(p, w)
    auto = solve(prob)  # enumeration proves these 4 x 20 instances in 0.1-0.7 s
    assert auto.status == "optimal"
    opt = auto.objective
    r = solve(prob, "milp", time_limit=0.3)
    assert r.status in ("time_limit", "optimal")
    assert r.best_bound <= opt + 1e-6 <= r.objective + 1e-6
    assert evaluate(prob, r.schedule).objective == pytest.approx(r.objective)


def test_refusals_and_wrong_solvers():
    with pytest.raises(TooLargeError, match="pair variables"):
        solve(unrelated_problem(np.ones((320, 4)), np.arange(1.0, 321.0)), "milp")
    with pytest.raises(TooLargeError, match=r"4\^30"):
        solve_enumerate(unrelated_problem(np.ones((30, 4)), np.arange(1.0, 31.0)))
    with pytest.raises(ModelError, match="one machine"):
        solve(unrelated_problem(np.ones((3, 2))), "wspt")
    with pytest.raises(ModelError, match="weights are equal"):
        solve(unrelated_problem(np.ones((3, 2)), [1.0, 2.0, 1.0]), "assignment")
    with pytest.raises(ModelError, match="unknown solver"):
        solve(unrelated_problem(np.ones((3, 2))), "magic")
    with pytest.raises(ModelError, match="use solver 'bnb'"):
        solve(load_problem(model_path("teaching/interference.toml")), "enumerate")
