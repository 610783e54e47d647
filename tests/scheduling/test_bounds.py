"""Every bound a searching solver reports is valid and the best it knows.

Valid: ``best_bound <= OPT <= objective`` (minimisation) at every node and time limit,
with OPT from an independent method (brute force over all assignments and orders, or
over the branch-and-bound class; the MILP for instances too large for brute force).
Best known: the final bound is at least every bound a progress line printed during the
same run (the issue: bnb printed "bound 1229.25" mid-search and then returned 1025.75,
because the final bound ignored the root bound).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from sched_oracles import brute_force_class, brute_force_classical

from tavc_sched.scheduling.instances import random_count_problem, random_table_problem
from tavc_sched.scheduling.reductions import identical_problem, unrelated_problem
from tavc_sched.scheduling.solvers import _common, solve
from tavc_sched.scheduling.solvers.bnb import _Search, solve_bnb
from tavc_sched.scheduling.solvers.branch_price import solve_branch_price

NODE_LIMITS = [*range(1, 25), 40, 60, 100, 200, 400, 1000, 3000]
TOL = 1e-6


@pytest.fixture
def report_at_once(monkeypatch):
    monkeypatch.setattr(_common, "PROGRESS_AFTER", 0.0)
    monkeypatch.setattr(_common, "PROGRESS_EVERY", 0.0)


@functools.cache
def classical_opt(seed: int) -> float:
    """Brute force once per seed (four solvers share it)."""
    prob = classical(seed)
    return brute_force_classical(prob.processing_matrix(), prob.weights)


def classical(seed: int, n_range=(4, 8)):
    """Small P or R instances with integer data (half identical machines, half unrelated)."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(*n_range))
    m = int(rng.integers(2, 4))
    if seed % 2:
        return identical_problem(rng.integers(1, 8, n).astype(float),
                                 rng.integers(1, 8, n).astype(float), m=m)
    return unrelated_problem(rng.integers(1, 20, (n, m)).astype(float),
                             rng.integers(1, 6, n).astype(float))


def interaction(seed: int, n: int = 4):
    """Count-based (3 machines) or coupled-table (2 machines) instances; brute force over
    the branch-and-bound class takes a few seconds at 4 jobs."""
    rng = np.random.default_rng(seed)
    return random_count_problem(rng, n, 3) if seed % 2 else random_table_problem(rng, n, 2)


def check_run(run, opt: float) -> object:
    """Run once with progress at every check; assert validity and best-known."""
    printed: list[float] = []
    r = run(lambda p: printed.append(p.bound))
    assert r.best_bound <= opt + TOL * max(1.0, opt), (r.status, r.best_bound, opt)
    assert r.objective >= opt - TOL * max(1.0, opt)
    assert all(b <= opt + TOL * max(1.0, opt) for b in printed)
    if printed:
        assert r.best_bound >= max(printed) - TOL * max(1.0, opt), (r.best_bound, max(printed))
    return r


def sweep(solver_run, opt: float) -> None:
    for nl in NODE_LIMITS:
        r = check_run(lambda cb, nl=nl: solver_run(node_limit=nl, progress=cb), opt)
        if r.status == "optimal":
            assert r.best_bound == pytest.approx(opt) and r.objective == pytest.approx(opt)
            break


@pytest.mark.parametrize("solver", ["enumerate", "milp", "branch_price", "bnb"])
@pytest.mark.parametrize("seed", range(8))
def test_classical_bounds_at_every_node_limit(report_at_once, solver, seed):
    prob = classical(seed)
    sweep(lambda **kw: solve(prob, solver, **kw), classical_opt(seed))


@pytest.mark.parametrize("seed", range(6))
def test_bnb_bounds_with_interaction(report_at_once, seed):
    prob = interaction(seed)
    opt, _ = brute_force_class(prob)
    sweep(lambda **kw: solve_bnb(prob, **kw), opt)


@pytest.mark.parametrize("seed", range(12))
def test_bnb_final_bound_is_at_least_the_root_bound_and_the_printed_ones(report_at_once, seed):
    # The regression: the final bound was the least bound of the open children, which can
    # lie below the root's own bound (the bound function is not monotone down the tree),
    # and below what progress had printed. Six jobs: too many for the brute force, so the
    # optimum here is the unlimited run's (test_bnb.py checks that against brute force).
    prob = interaction(seed, n=6 if seed % 2 else 5)
    opt = solve_bnb(prob).objective
    root = _Search(prob, _common.Limits()).lower_bound(
        0.0, 0.0, (None,) * prob.m, (1 << prob.n) - 1)
    for nl in NODE_LIMITS:
        r = check_run(lambda cb, nl=nl: solve_bnb(prob, node_limit=nl, progress=cb), opt)
        assert r.best_bound >= min(root, r.objective) - 1e-9
        if r.status == "optimal":
            break


@pytest.mark.parametrize("seed", [7, 9])
def test_enumerate_larger_instances_against_the_milp(report_at_once, seed):
    # 10-12 jobs: brute force is too slow; the MILP is the second method. On these two the
    # enumeration's open bound used to fall below what it had printed (seed 7: final
    # 3617.3 after printing 3803.7; OPT 4551).
    rng = np.random.default_rng(seed)
    n = int(rng.integers(9, 13))
    m = int(rng.integers(2, 4))
    if seed % 2:
        prob = identical_problem(rng.integers(1, 30, n).astype(float),
                                 rng.integers(1, 30, n).astype(float), m=m)
    else:
        prob = unrelated_problem(rng.integers(1, 30, (n, m)).astype(float),
                                 rng.integers(1, 30, n).astype(float))
    opt = solve(prob, "milp").objective
    for nl in [1, 3, 10, 30, 100, 300, 1000, 3000]:
        r = check_run(lambda cb, nl=nl: solve(prob, "enumerate", node_limit=nl, progress=cb), opt)
        if r.status == "optimal":
            break


@pytest.mark.parametrize("time_limit", [1e-4, 1e-3, 0.01, 0.05, 0.2])
@pytest.mark.parametrize("solver", ["enumerate", "milp", "branch_price", "bnb"])
def test_time_limits(report_at_once, solver, time_limit):
    prob = classical(4, n_range=(7, 8))
    opt = brute_force_classical(prob.processing_matrix(), prob.weights)
    check_run(lambda cb: solve(prob, solver, time_limit=time_limit, progress=cb), opt)


def test_branch_price_requeue_after_a_node_limit_does_not_crash(report_at_once):
    # Without heuristics this P3 instance needs 5 nodes. A node stopped by a limit went
    # back on the heap with the last child's sequence number, so (bound, depth, seq) tied
    # and heapq compared the numpy arrays: ValueError (tavc solve exited 3).
    rng = np.random.default_rng(13)
    n = int(rng.integers(6, 16))
    m = int(rng.integers(2, 4))
    prob = identical_problem(rng.integers(1, 8, n).astype(float),
                             rng.integers(1, 8, n).astype(float), m=m)
    opt = solve(prob, "milp").objective
    full = solve_branch_price(prob, heuristics=False)
    assert full.objective == pytest.approx(opt) and full.nodes > 2
    for nl in range(1, full.nodes + 2):
        check_run(lambda cb, nl=nl: solve_branch_price(prob, node_limit=nl, heuristics=False,
                                                       progress=cb), opt)


def test_branch_price_node_limit_counts_solved_nodes():
    # This instance is closed at the root (an unlimited run solves 1 node); node_limit=1
    # used to stop before the root's column generation ran, with the trivial bound
    # Σ w min p = 301 instead of OPT = 605.
    rng = np.random.default_rng(13)
    n = int(rng.integers(6, 16))
    m = int(rng.integers(2, 4))
    prob = identical_problem(rng.integers(1, 8, n).astype(float),
                             rng.integers(1, 8, n).astype(float), m=m)
    assert solve_branch_price(prob).nodes == 1
    r = solve_branch_price(prob, node_limit=1)
    assert r.status == "optimal" and r.best_bound == r.objective == 605.0
