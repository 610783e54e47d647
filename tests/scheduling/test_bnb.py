"""Branch and bound for interaction-dependent problems, against brute force over its class."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sched_oracles import SEEDS, brute_force_class

from tavc_sched._errors import TooLargeError
from tavc_sched.model import (
    AllocationTable,
    CountBased,
    Job,
    Machine,
    Problem,
    TaskClass,
    load_problem,
    model_path,
)
from tavc_sched.scheduling.instances import random_count_problem, random_table_problem
from tavc_sched.scheduling.schedule import Schedule
from tavc_sched.scheduling.semantics import evaluate
from tavc_sched.scheduling.solvers import solve
from tavc_sched.scheduling.solvers.bnb import min_times, solve_bnb


def check_against_brute_force(prob):
    expected, _ = brute_force_class(prob)
    r = solve(prob, "bnb")
    assert r.status == "optimal"
    assert r.objective == pytest.approx(expected, rel=1e-9)
    # The schedule it returns reproduces its objective under the event sweep.
    assert evaluate(prob, r.schedule).objective == pytest.approx(r.objective, rel=1e-9)
    return r


@settings(max_examples=12, deadline=None)
@given(seed=SEEDS, n=st.integers(1, 4), m=st.integers(2, 3))
def test_bnb_matches_brute_force_count_based(seed, n, m):
    if m == 3 and n == 4:
        n = 3  # keep the brute force small
    check_against_brute_force(random_count_problem(np.random.default_rng(seed), n, m))


@settings(max_examples=10, deadline=None)
@given(seed=SEEDS, n=st.integers(1, 4))
def test_bnb_matches_brute_force_coupled_table(seed, n):
    # Classes interact with each other here (not sc), times per machine arbitrary.
    check_against_brute_force(random_table_problem(np.random.default_rng(seed), n, 2))


def test_idling_strictly_helps_and_bnb_finds_it():
    # One class, two identical robots; a unit of work takes 1 alone, 4 with both robots on
    # the class. H (w 10) and L (w 1), unit work.
    #   Non-delay (start whatever a free machine can start): both at 0, both end at 4:
    #       10*4 + 1*4 = 44.  It is the only non-delay schedule up to symmetry.
    #   Idle m2 until H completes: H in [0, 1], L alone in [1, 2]: 10*1 + 1*2 = 12.
    prob = Problem(
        machines=(Machine("r1"), Machine("r2")),
        classes=(TaskClass("A"),),
        jobs=(Job("H", weight=10.0), Job("L", weight=1.0)),
        interaction=CountBased(np.array([[1.0, 4.0]])),
    )
    assert evaluate(prob, Schedule([[0], [1]])).objective == 44.0
    r = check_against_brute_force(prob)
    assert r.objective == 12.0
    ev = evaluate(prob, r.schedule)
    assert ev.start[1] == 1.0  # L waits although a machine was free at 0


def test_idling_needs_a_wait_on_another_machine():
    # Coupled table: A on m1 takes 1 alone, B on m2 takes 1 alone, both together take 10
    # each; the swapped machines take 100. Parallel: 10 + 10 = 20; same machine: A then
    # B on m1: 1 + 101 = 102. Best: m2 idles until A is done: 1 + 2 = 3.
    entries = {
        (0, 1): (10.0, 10.0),
        (0, None): (1.0, 0.0),
        (None, 1): (0.0, 1.0),
        (1, None): (100.0, 0.0),
        (None, 0): (0.0, 100.0),
        (1, 0): (100.0, 100.0),
        (0, 0): (50.0, 50.0),
        (1, 1): (50.0, 50.0),
    }
    prob = Problem(
        machines=(Machine("m1"), Machine("m2")),
        classes=(TaskClass("A"), TaskClass("B")),
        jobs=(Job("a", cls=0), Job("b", cls=1)),
        interaction=AllocationTable(entries),
        allow_idle=True,
    )
    r = check_against_brute_force(prob)
    assert r.objective == 3.0
    assert r.schedule.to_mapping(prob) == {"m1": ["a"], "m2": [{"job": "b", "after": ["a"]}]}


@pytest.mark.parametrize("name", ["idling", "interference", "synergy"])
def test_shipped_interaction_models(name):
    check_against_brute_force(load_problem(model_path(f"teaching/{name}.toml")))


def test_bnb_equals_enumeration_on_classical():
    prob = load_problem(model_path("teaching/classical_r.toml"))
    assert solve(prob, "bnb").objective == pytest.approx(solve(prob, "enumerate").objective)


def test_min_times_is_a_lower_bound_on_every_allocation():
    prob = random_count_problem(np.random.default_rng(5), 5, 3)
    q = min_times(prob)
    # Hand check for the count kind: work * min over n of t[k, n-1] (enough jobs for n).
    t = np.asarray(prob.interaction.times)
    for i, job in enumerate(prob.jobs):
        same = sum(1 for other in prob.jobs if other.cls == job.cls)
        assert q[i].tolist() == pytest.approx([job.work * t[job.cls, : min(same, 3)].min()] * 3)


def test_limits_and_refusal():
    prob = random_count_problem(np.random.default_rng(2), 7, 3)
    opt = solve_bnb(prob).objective
    r = solve_bnb(prob, node_limit=5)
    assert r.status == "node_limit"
    assert r.best_bound <= opt + 1e-9
    if r.schedule is not None:
        assert r.objective >= opt - 1e-9
    big = random_count_problem(np.random.default_rng(2), 14, 3)
    with pytest.raises(TooLargeError, match="schedules"):
        solve_bnb(big)
    r = solve_bnb(big, time_limit=0.2)
    assert r.status in ("time_limit", "optimal") and r.runtime < 5
