"""Theorem 1: the reduced R_ID (P_ID2) instance has the classical instance's optimum."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sched_oracles import SEEDS, brute_force_class, brute_force_classical, random_unrelated

from tavc_sched._errors import ModelError
from tavc_sched.model import load_problem, model_path
from tavc_sched.scheduling.classify import classify
from tavc_sched.scheduling.reductions import (
    identical_problem,
    to_interaction_dependent,
    unrelated_problem,
)
from tavc_sched.scheduling.semantics import evaluate
from tavc_sched.scheduling.solvers import solve


def agree(classical):
    reduced = to_interaction_dependent(classical)
    assert not reduced.is_classical  # the solvers must treat it as interaction-dependent
    opt = solve(classical, "enumerate").objective
    assert solve(classical, "milp").objective == pytest.approx(opt)
    bnb = solve(reduced, "bnb")
    assert bnb.status == "optimal" and bnb.objective == pytest.approx(opt)
    # The reduced optimal schedule is optimal for the classical instance, and vice versa.
    assert evaluate(classical, bnb.schedule).objective == pytest.approx(opt)
    assert evaluate(reduced, solve(classical, "enumerate").schedule).objective == pytest.approx(opt)
    return reduced, opt


@settings(max_examples=12, deadline=None)
@given(seed=SEEDS, n=st.integers(1, 4), m=st.integers(2, 3))
def test_r_reduction_preserves_optimum_against_brute_force(seed, n, m):
    n = min(n, 3) if m == 3 else n  # keep the brute force over schedules small
    p, w = random_unrelated(np.random.default_rng(seed), n, m)
    reduced, opt = agree(unrelated_problem(p, w))
    assert brute_force_classical(p, w) == pytest.approx(opt)
    assert brute_force_class(reduced)[0] == pytest.approx(opt)


@settings(max_examples=12, deadline=None)
@given(seed=SEEDS, n=st.integers(2, 7))
def test_p2_reduction_preserves_optimum(seed, n):
    rng = np.random.default_rng(seed)
    classical = identical_problem(
        rng.integers(1, 20, n).astype(float), rng.integers(1, 6, n).astype(float), m=2
    )
    reduced, opt = agree(classical)
    assert brute_force_classical(classical.processing_matrix(), classical.weights) == pytest.approx(
        opt
    )


def test_reduced_g_only_reads_the_jobs_own_machine():
    p = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]])
    reduced = to_interaction_dependent(unrelated_problem(p))
    for alloc in [(0, None, None), (0, 1, 2), (0, 2, None), (0, None, 1)]:
        assert reduced.time(0, 0, alloc) == 1.0
    assert reduced.time(2, 1, (None, 2, 0)) == 8.0


def test_classification_of_reduced_instances():
    assert (
        classify(
            to_interaction_dependent(unrelated_problem(np.ones((3, 3)), [1.0, 2.0, 3.0]))
        ).notation
        == "R_ID||ΣwjCj"
    )
    p2 = to_interaction_dependent(identical_problem([1.0, 2.0], [1.0, 2.0], m=2))
    assert classify(p2).notation == "P_ID2||ΣwjCj"
    with pytest.raises(ModelError, match="reduces classical"):
        to_interaction_dependent(load_problem(model_path("teaching/interference.toml")))
