import numpy as np
import pytest
from games_helpers import TABLE5, TABLE6, random_game

from tavc_sched.games.bimatrix import all_equilibria
from tavc_sched.games.classify import classify, pareto_dominators
from tavc_sched.games.correlated import correlated_equilibrium, obedience_matrix
from tavc_sched.games.game import Game
from tavc_sched.games.welfare import welfare_report

# Aumann's chicken: (C,C) 6/6, (C,D) 2/7, (D,C) 7/2, (D,D) 0/0.
CHICKEN = Game.from_bimatrix([[6, 2], [7, 0]], [[6, 7], [2, 0]])


def test_table5_welfare_by_hand():
    r = welfare_report(TABLE5)
    # optimum [k1,k1] = 3 + 3 = 6; equilibrium [k2,k2] = 4 + 4 = 8; costs: PoA = 8 / 6
    assert (r.optimum, r.optimal_profiles, r.worst_equilibrium) == (6, [(0, 0)], 8)
    assert r.price_of_anarchy == pytest.approx(4 / 3) and r.price_of_stability == pytest.approx(4 / 3)


def test_reward_orientation_of_the_ratios():
    # Same times read as reward rates 1/g: [k1,k1] 1/3 + 1/3 = 0.667 but [k1,k2]
    # 1/5 + 1/2 = 0.7 is the throughput optimum; the equilibrium [k2,k2] gives 1/4 + 1/4.
    # Maximising: PoA = 0.7 / 0.5 = 1.4 (>= 1, like the cost version).
    g = TABLE5.with_payoffs(1 / TABLE5.payoffs, maximize=True)
    r = welfare_report(g)
    assert r.optimal_profiles == [(0, 1), (1, 0)] and r.price_of_anarchy == pytest.approx(1.4)


def test_table6_no_equilibrium_no_ratio():
    r = welfare_report(TABLE6)
    assert r.price_of_anarchy is None and r.optimum == 4 and r.optimal_profiles == [(0, 0), (1, 1)]


def test_classification_of_the_paper_tables():
    c5 = classify(TABLE5)
    assert {"unique_pure_equilibrium", "prisoners_dilemma", "suboptimal_equilibria", "potential_game"} <= set(c5.labels)
    assert c5.pareto_dominators == {(1, 1): [(0, 0)]}
    c6 = classify(TABLE6)
    assert {"no_pure_equilibrium", "closed_cycle"} <= set(c6.labels)
    assert "prisoners_dilemma" not in c6.labels


def test_coordination_game_is_not_a_dilemma():
    g = Game.from_bimatrix([[2, 0], [0, 1]], [[2, 0], [0, 1]])
    c = classify(g)
    assert "multiple_pure_equilibria" in c.labels and "prisoners_dilemma" not in c.labels
    assert pareto_dominators(g, (1, 1)) == [(0, 0)]  # dominated, but by an equilibrium


def test_chicken_best_correlated_equilibrium():
    # Known optimum: 1/2 on (C,C), 1/4 on each of (C,D), (D,C): welfare 6 + 9/2 = 10.5.
    # Told C, a player believes (C,C) 2/3, (C,D) 1/3: C pays 14/3, D pays 14/3 (tight).
    ce = correlated_equilibrium(CHICKEN, "best")
    assert ce.welfare == pytest.approx(10.5, abs=1e-6)
    assert ce.distribution == pytest.approx(np.array([[0.5, 0.25], [0.25, 0]]), abs=1e-6)
    # worst: 0.4 on each of (C,D), (D,C) and 0.2 on (D,D): welfare 0.8 * 9 = 7.2. Told C
    # only (C,D) happens (C pays 2 > 0); told D, (D,C) 2/3, (D,D) 1/3: D pays 14/3 = C's 14/3.
    worst = correlated_equilibrium(CHICKEN, "worst")
    assert worst.welfare == pytest.approx(7.2, abs=1e-6)
    assert worst.distribution == pytest.approx(np.array([[0, 0.4], [0.4, 0.2]]), abs=1e-6)


def test_correlated_range_brackets_nash_equilibria():
    rng = np.random.default_rng(1)
    for _ in range(8):
        g = random_game(rng, (3, 3), values=5)
        best = correlated_equilibrium(g, "best")
        worst = correlated_equilibrium(g, "worst")
        assert best.max_violation < 1e-7
        for e in all_equilibria(g).extreme:
            w = float(sum(e.payoffs))
            assert worst.welfare - 1e-6 <= w <= best.welfare + 1e-6


def test_obedience_rows_for_table5():
    # 2 players x 2 ordered (a, b) pairs = 4 constraints on 4 profiles
    M = obedience_matrix(TABLE5).toarray()
    assert M.shape == (4, 4)
    # row (m1, k1 -> k2): on (k1,k1) the cost falls 3 -> 2 (utility gain +1), on (k1,k2) 5 -> 4 (+1)
    assert M[0].tolist() == [1, 1, 0, 0]
    ce = correlated_equilibrium(TABLE5, "best")
    assert ce.welfare == pytest.approx(8)


def test_one_strategy_games_are_handled():
    # a single class: nothing to disobey, the only profile is the equilibrium
    g = Game(np.array([[[2.0]], [[3.0]]]).reshape(2, 1, 1))
    assert correlated_equilibrium(g).welfare == pytest.approx(5)
    assert classify(g).pure_equilibria == [(0, 0)]


def test_classify_with_precomputed_results_matches_and_analyse_computes_each_once(monkeypatch):
    import importlib

    # (the package re-exports functions under these names, so fetch the modules themselves)
    analysis_mod = importlib.import_module("tavc_sched.games.analysis")
    classify_mod = importlib.import_module("tavc_sched.games.classify")
    from tavc_sched.games.congestion import congestion_structure
    from tavc_sched.games.potential import exact_potential
    from tavc_sched.games.pure import pure_equilibria
    from tavc_sched.games.response_graph import sink_components

    rng = np.random.default_rng(5)
    for g in (TABLE5, TABLE6, CHICKEN, random_game(rng, (2, 2, 2), values=2)):
        eqs = pure_equilibria(g)
        given = classify(g, equilibria=eqs, welfare=welfare_report(g, eqs), potential=exact_potential(g),
                         congestion=congestion_structure(g), sinks=sink_components(g, "better"))
        assert given == classify(g)
    # analyse hands its results to classify, so classify's own calls are never made
    expected = [(g, classify(g)) for g in (TABLE5, TABLE6)]

    def refuse(*args, **kwargs):
        raise AssertionError("computed a second time")

    for name in ("pure_equilibria", "welfare_report", "exact_potential", "congestion_structure",
                 "sink_components"):
        monkeypatch.setattr(classify_mod, name, refuse)
    for g, c in expected:
        r = analysis_mod.analyse(g)["classification"]
        assert r["labels"] == c.labels and r["notes"] == c.notes
