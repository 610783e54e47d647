"""Public Python entry points check their arguments at the boundary.

Wrong type: ``TypeError`` saying what was expected and how to fix the call. Wrong value:
``ModelError`` (a ``ValueError``) naming the argument. Never an ``AttributeError`` or
``IndexError`` from deep inside, never a silent coercion (the issue: ``solve("x.toml")``
raised AttributeError, ``time_limit="5"`` a TypeError about ``>``, ``node_limit=2.5``
was accepted; ``class_time`` blamed ``allow_idle`` for a wrong-length allocation).
"""

from __future__ import annotations

import numpy as np
import pytest

from tavc_sched._errors import ModelError
from tavc_sched.games import (
    all_equilibria,
    analyse,
    design_rewards,
    frequencies_of,
    game_from_problem,
    pure_equilibria,
    ratio_range,
    stationary_distribution,
    stochastically_stable,
    welfare_report,
)
from tavc_sched.games.slots import optimal_allocation, slot_report, slot_values, throughput
from tavc_sched.games.vacancy import predict_vacancy
from tavc_sched.model import load_problem, model_path
from tavc_sched.scheduling import Schedule, classify, evaluate, solve

P2 = model_path("teaching/p2_wspt.toml")
T5 = model_path("paper/table5.toml")
CN = model_path("teaching/circuits_cn.toml")


@pytest.fixture(scope="module")
def q():
    return load_problem(P2)


@pytest.fixture(scope="module")
def t5():
    return load_problem(T5)


# ------------------------------------------------------------ paths are accepted
def test_solve_evaluate_classify_accept_a_path(q):
    # P2||ΣwC from the file: the same result as from the loaded problem.
    r = solve(str(P2))
    assert r.objective == solve(q).objective and r.status == "optimal"
    assert solve(P2).objective == r.objective  # a pathlib.Path too
    assert evaluate(str(P2), r.schedule).objective == pytest.approx(r.objective)
    assert classify(str(P2)).notation == classify(q).notation
    assert game_from_problem(str(T5), "cost").payoff((0, 1)) == (5.0, 2.0)  # Table 5
    assert frequencies_of(str(CN)).shape == (2, 7)


def test_a_path_that_does_not_validate_is_a_model_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[[machines]]\nname = 'm'\nspeed = -1\n")
    with pytest.raises(ModelError, match=r"bad\.toml: machines\[0\]\.speed"):
        solve(str(bad))


# ------------------------------------------------------------ solve's arguments
@pytest.mark.parametrize("kwargs, exc, words", [
    ({"time_limit": "5"}, TypeError, "time_limit must be a number or None, got str '5'; pass a number, e.g. time_limit=5"),
    ({"node_limit": 2.5}, TypeError, "node_limit must be an integer or None, got float 2.5"),
    ({"node_limit": True}, TypeError, "node_limit must be an integer"),
    ({"node_limit": "10"}, TypeError, "node_limit must be an integer"),
    ({"time_limit": float("nan")}, ModelError, "time_limit: expected a finite number"),
    ({"time_limit": 0}, ModelError, "time_limit: expected a number > 0"),
    ({"node_limit": 0}, ModelError, "node_limit: expected an integer >= 1"),
    ({"progress": 5}, TypeError, "progress must be a callable"),
    ({"solver": 3}, TypeError, "solver must be a str"),
])
@pytest.mark.parametrize("solver", ["auto", "bnb", "enumerate", "milp"])
def test_solve_arguments(q, kwargs, exc, words, solver):
    kwargs = {"solver": solver, **kwargs}
    with pytest.raises(exc) as info:
        solve(q, **kwargs)
    assert words in str(info.value)


def test_portfolio_checks_node_limit_before_using_it():
    # 'enumerate+milp' used node_limit (min with its budget) before any solver checked it.
    from tavc_sched.scheduling.reductions import unrelated_problem
    from tavc_sched.scheduling.solvers import choose_solver

    prob = unrelated_problem(np.full((12, 4), 1 / 3), np.arange(1.0, 13.0))
    assert choose_solver(prob) == "enumerate+milp"
    with pytest.raises(TypeError, match="node_limit must be an integer"):
        solve(prob, node_limit="5")


@pytest.mark.parametrize("bad, exc, words", [
    (None, TypeError, "problem must be a Problem or the path of a model file, got NoneType"),
    (42, TypeError, "load one with tavc_sched.model.load_problem(path)"),
])
def test_solve_wrong_problem(bad, exc, words):
    with pytest.raises(exc) as info:
        solve(bad)
    assert words in str(info.value)


def test_evaluate_wants_a_schedule(q):
    with pytest.raises(TypeError, match=r"schedule must be a Schedule, got list .*Schedule\(\[\[0, 1\], \[2\]\]\)"):
        evaluate(q, [[0, 1], [2, 3, 4]])
    with pytest.raises(TypeError, match="schedule must be a Schedule"):
        evaluate(q, None)
    # the duck-typed problems evaluate documents still work
    from types import SimpleNamespace as NS
    prob = NS(m=1, n=1, machines=[NS(name="M")], jobs=[NS(name="a", weight=2.0)],
              time=lambda i, j, A: 3.0)
    assert evaluate(prob, Schedule([[0]])).objective == 6.0  # 2 * 3


# ------------------------------------------------------------ class_time / time
def test_class_time_messages(t5):
    # wrong length: was "the table defines no time for allocation [k1]; idle machines
    # need allow_idle = true"
    with pytest.raises(ModelError, match=r"class_alloc: expected one entry per machine \(2: m1, m2\), got 1"):
        t5.class_time(0, 0, (0,))
    # out-of-range class: was "does not put class 5 on machine 0" (or an IndexError)
    with pytest.raises(ModelError, match=r"class_alloc\[0\]: expected a class index 0..1 \(k1, k2\)"):
        t5.class_time(5, 0, (5, 0))
    with pytest.raises(ModelError, match=r"k: expected a class index 0..1 \(k1, k2\), got 5"):
        t5.class_time(5, 0, (0, 0))
    with pytest.raises(ModelError, match=r"j: expected a machine index 0..1 \(m1, m2\), got 3"):
        t5.class_time(0, 3, (0, 0))
    with pytest.raises(ModelError, match="puts class k2 on machine m1, not class k1"):
        t5.class_time(0, 0, (1, 0))
    with pytest.raises(TypeError, match=r"use problem.index\('class', 'k1'\)"):
        t5.class_time(0, 0, ("k1", 0))
    assert t5.class_time(0, 0, [0, 1]) == 5.0  # a list is a sequence too (Table 5: 5/2)


def test_time_messages(q):
    with pytest.raises(ModelError, match=r"alloc: expected one entry per machine \(2: M1, M2\)"):
        q.time(0, 0, (0,))
    with pytest.raises(ModelError, match="puts idle on machine M1, not job J1"):
        q.time(0, 0, (None, 0))
    with pytest.raises(ModelError, match=r"alloc\[1\]: expected a job index 0..4"):
        q.time(0, 0, (0, -1))  # a negative index is not "the last job"
    assert q.time(0, 0, (0, None)) == q.jobs[0].work  # identical machines: g = work


# ------------------------------------------------------------ games
def test_game_from_problem_arguments(t5):
    with pytest.raises(TypeError, match="idle must be True or False or None, got str 'yes'"):
        game_from_problem(t5, idle="yes")
    with pytest.raises(ModelError, match=r"values\[1\]: expected a finite value"):
        game_from_problem(t5, values=[1.0, float("inf")])
    with pytest.raises(ModelError, match=r"values\[0\]: .*magnitude"):
        game_from_problem(t5, values=[1e300, 1.0])
    with pytest.raises(TypeError, match="max_profiles must be an integer"):
        game_from_problem(t5, max_profiles=2.5)
    with pytest.raises(TypeError, match="problem must be a Problem or the path"):
        game_from_problem(None)


@pytest.mark.parametrize("call, exc, words", [
    (lambda g, t5: analyse(t5), TypeError, "game must be a Game, got Problem; build a problem's game with tavc_sched.games.game_from_problem(problem)"),
    (lambda g, t5: welfare_report("x"), TypeError, "game must be a Game, got str"),
    (lambda g, t5: analyse(g, epsilon="0.1"), TypeError, "epsilon must be a number, got str '0.1'"),
    (lambda g, t5: analyse(g, epsilon=-1), ModelError, "epsilon: expected a number >= 0"),
    (lambda g, t5: analyse(g, use_gambit="no"), TypeError, "use_gambit must be True or False"),
    (lambda g, t5: pure_equilibria(g, float("nan")), ModelError, "epsilon: expected a finite number"),
    (lambda g, t5: all_equilibria(g, max_denominator=2.5), TypeError, "max_denominator must be an integer"),
    (lambda g, t5: all_equilibria(g, exact="yes"), TypeError, "exact must be True or False or None"),
    (lambda g, t5: stationary_distribution(g, "0.1"), TypeError, "epsilon must be a number"),
    (lambda g, t5: stationary_distribution(g, 0.0), ModelError, "epsilon: expected a number > 0"),
    (lambda g, t5: stochastically_stable(g, [0.1, 0]), ModelError, "epsilons[1]: expected a number > 0"),
    (lambda g, t5: stochastically_stable(g, 0.1), TypeError, "epsilons must be a sequence"),
])
def test_game_function_arguments(t5, call, exc, words):
    g = game_from_problem(t5)
    with pytest.raises(exc) as info:
        call(g, t5)
    assert words in str(info.value)


def test_reward_design_targets(t5):
    rate = game_from_problem(t5, "reward", values=np.ones(2))
    with pytest.raises(ModelError, match=r"target: expected one strategy index per player \(2: m1, m2\), got 1"):
        design_rewards(rate, (0,))
    with pytest.raises(ModelError, match=r"target\[1\]: expected a strategy index of player m2: 0..1 \(k1, k2\), got 5"):
        design_rewards(rate, (0, 5))
    with pytest.raises(ModelError, match=r"b: expected a class index 0..1, got 5"):
        ratio_range(rate, (0, 1), 0, 5)
    with pytest.raises(ModelError, match="expected a != b"):
        ratio_range(rate, (0, 1), 1, 1)
    # Table 5 with unit values: [k1, k2] holds when m1 prefers k1 (w1/5 >= w2/4) and m2
    # prefers k2 (w2/2 >= w1/3): w1/w2 in [5/4, 3/2].
    lo, hi = ratio_range(rate, [0, 1])
    assert (lo, hi) == pytest.approx((1.25, 1.5), abs=1e-6)


# ------------------------------------------------------------ slots and vacancies
@pytest.fixture(scope="module")
def c():
    return frequencies_of(load_problem(CN))


@pytest.mark.parametrize("call, exc, words", [
    (lambda c: slot_report(c, [2200, 2000], 2.5), TypeError, "n_robots must be an integer, got float 2.5"),
    (lambda c: slot_report(c, [2200, 2000], -1), ModelError, "n_robots: expected an integer >= 0"),
    (lambda c: slot_report(c, [2200, 2000], 100), ModelError, "n_robots: 100 robots but c only covers 6 per class"),
    (lambda c: slot_report(c, [2200, 2000], 3, allow_idle="no"), TypeError, "allow_idle must be True or False"),
    (lambda c: slot_values(c, [float("inf"), 1]), ModelError, "values: class values must be finite"),
    (lambda c: slot_values("abc", [1, 1]), TypeError, "c must be a (K, N+1) table of numbers"),
    (lambda c: throughput(c, [2200, 2000], (1, 1, 1)), ModelError, "counts: expected 2 entries (one per class), got 3"),
    (lambda c: throughput(c, [2200, 2000], (10, 1)), ModelError, "counts[0]: expected 0..6 robots"),
    (lambda c: throughput(c, [2200, 2000], (1.5, 1)), TypeError, "counts[0] must be an integer"),
    (lambda c: optimal_allocation(c, [2200, 2000], 3, method=3), ModelError, "expected auto, greedy, dp or brute"),
    (lambda c: predict_vacancy(c, [2200, 2000], (3, 3), 1.0), TypeError, "remove_class must be an integer class index"),
    (lambda c: predict_vacancy(c, [2200, 2000], (3, 3), 5), ModelError, "remove_class: expected a class index 0..1"),
    (lambda c: predict_vacancy(c, [2200, 2000], (3, 3, 0), 0), ModelError, "counts: expected 2 entries"),
])
def test_slot_function_arguments(c, call, exc, words):
    with pytest.raises(exc) as info:
        call(c)
    assert words in str(info.value)


def test_valid_calls_still_answer(c):
    # circuits_cn: c[k, n] for identical circuits; with w = (2200, 2000) and 6 robots the
    # optimum is 3:3 (the shipped example; slot_report's own tests derive it).
    assert slot_report(c, [2200, 2000], 6).optimum.counts == (3, 3)
    assert throughput(c, [2200, 2000], (3, 3)) == pytest.approx(2200 * c[0, 3] + 2000 * c[1, 3])
    assert predict_vacancy(c, np.array([2200, 2000]), np.array([3, 3]), np.int64(0)).after == (2, 3)
