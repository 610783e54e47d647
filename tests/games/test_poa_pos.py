"""Price of anarchy against price of stability on games with two pure equilibria.

Every other test game has at most one pure equilibrium, where PoA = PoS, so swapping
the two went unnoticed (a mutation check found it). Here the equilibria differ in
welfare, so PoA (worst equilibrium) and PoS (best equilibrium) differ.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from tavc_sched.cli import main
from tavc_sched.games.analysis import analyse
from tavc_sched.games.game import Game
from tavc_sched.games.slots import frequencies_from_times, slot_report
from tavc_sched.games.welfare import welfare_report

# Count-based synergy, two robots, w = (1, 1). Times with n robots: A (1, 0.5), B (1, 0.6),
# so c[A] = (0, 1/1, 2/0.5) = (0, 1, 4) and c[B] = (0, 1, 2/0.6) = (0, 1, 10/3).
# Average rewards w c[k, n] / n: A alone 1, A shared 2; B alone 1, B shared 5/3.
#   (2, 0): staying on A pays 2 >= B alone 1            -> equilibrium, T = 4
#   (0, 2): staying on B pays 5/3 >= A alone 1          -> equilibrium, T = 10/3
#   (1, 1): the robot on A gets 1 < 5/3 by joining B    -> not an equilibrium
# Optimum T = 4 at (2, 0): PoA = 4 / (10/3) = 1.2, PoS = 4 / 4 = 1.
TIMES = [[1.0, 0.5], [1.0, 0.6]]
MODEL = """
[problem]
name = "two_equilibria"
[[machines]]
name = "r1"
[[machines]]
name = "r2"
[[classes]]
name = "A"
value = 1.0
[[classes]]
name = "B"
value = 1.0
[interaction]
kind = "count"
[interaction.times]
A = [1.0, 0.5]
B = [1.0, 0.6]
"""


def test_welfare_report_reward_game():
    # Coordination: both get 2 at (k1, k1), 1 at (k2, k2), 0 when apart. Equilibria
    # (k1,k1) welfare 4 and (k2,k2) welfare 2; optimum 4: PoA = 4/2 = 2, PoS = 4/4 = 1.
    g = Game.from_bimatrix([[2, 0], [0, 1]], [[2, 0], [0, 1]])
    r = welfare_report(g)
    assert (r.best_equilibrium, r.worst_equilibrium) == (4, 2)
    assert r.price_of_anarchy == 2 and r.price_of_stability == 1


def test_welfare_report_cost_game():
    # Costs: 1 each at (k1,k1), 2 each at (k2,k2), 3 each when apart. Both diagonal
    # profiles are equilibria (moving costs 3); totals 2 and 4, optimum 2:
    # PoA = worst / OPT = 4/2 = 2, PoS = best / OPT = 2/2 = 1.
    g = Game.from_bimatrix([[1, 3], [3, 2]], [[1, 3], [3, 2]], maximize=False)
    r = welfare_report(g)
    assert (r.best_equilibrium, r.worst_equilibrium) == (2, 4)
    assert r.price_of_anarchy == 2 and r.price_of_stability == 1


def test_analyse_keeps_the_two_apart():
    g = Game.from_bimatrix([[2, 0], [0, 1]], [[2, 0], [0, 1]])
    r = analyse(g)
    assert r["price_of_anarchy"] == 2 and r["price_of_stability"] == 1


def test_slot_report_two_equilibria():
    rep = slot_report(frequencies_from_times(TIMES), [1, 1], 2)
    assert rep.optimum.counts == (2, 0) and rep.optimum.throughput == pytest.approx(4)
    assert sorted(e.counts for e in rep.equilibria) == [(0, 2), (2, 0)]
    assert rep.price_of_anarchy == pytest.approx(1.2) and rep.price_of_stability == pytest.approx(1)


def test_cli_slots_and_nash_report_both(capsys, tmp_path):
    f = tmp_path / "two.toml"
    f.write_text(MODEL)
    assert main(["slots", str(f), "--robots", "2", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["price_of_anarchy"] == pytest.approx(1.2) and d["price_of_stability"] == pytest.approx(1)
    assert main(["nash", str(f), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    # The game has the same two pure equilibria: [A, A] welfare 4, [B, B] welfare 10/3.
    assert [e["profile"] for e in d["pure_equilibria"]] == [["A", "A"], ["B", "B"]]
    assert d["price_of_anarchy"] == pytest.approx(1.2) and d["price_of_stability"] == pytest.approx(1)
    # The mixed one: q on A makes A (2q + 1 - q) equal B (q + 5/3 (1 - q)): q = 2/5.
    mixed = sorted(e["probabilities"][0][0] for e in d["mixed_equilibria"])
    assert mixed == pytest.approx([0.0, 0.4, 1.0])
    assert np.isclose(sorted(e["payoffs"][0] for e in d["mixed_equilibria"])[0], 1.4)
