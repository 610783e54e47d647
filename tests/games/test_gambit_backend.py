import sys

import numpy as np
import pytest
from games_helpers import GAMBIT_MISSING, TABLE6, random_game

from tavc_sched._errors import SolverError
from tavc_sched.games.gambit_backend import gambit_equilibria, gambit_pure_equilibria
from tavc_sched.games.game import Game
from tavc_sched.games.pure import pure_equilibria


@pytest.fixture(autouse=True)
def _needs_pygambit(request):
    # The error path below runs without pygambit; every other test needs the oracle.
    if request.node.name != "test_missing_pygambit_is_a_solver_error":
        pytest.importorskip("pygambit", reason=GAMBIT_MISSING)


def test_three_player_matching_pennies_variant():
    # Player i wants to match player i+1 (mod 3) with payoff 1, else 0... each player's payoff
    # depends only on its successor: the unique equilibrium has everyone mixing 1/2.
    pay = np.zeros((3, 2, 2, 2))
    for prof in np.ndindex(2, 2, 2):
        for i in range(3):
            nxt = prof[(i + 1) % 3]
            pay[(i, *prof)] = 1.0 if (prof[i] == nxt) != (i == 2) else 0.0
    g = Game(pay)
    assert pure_equilibria(g) == []
    eqs = gambit_equilibria(g, "logit")
    assert eqs and all(e.regret < 1e-6 for e in eqs)
    assert np.allclose(eqs[0].as_floats(), 0.5, atol=1e-4)


def test_pure_reference_matches_ours():
    rng = np.random.default_rng(0)
    g = random_game(rng, (2, 3, 2), values=3)
    assert gambit_pure_equilibria(g) == pure_equilibria(g)


def test_enummixed_two_players():
    assert [e.as_floats() for e in gambit_equilibria(TABLE6, "enummixed")] == [[[0.5, 0.5], [0.5, 0.5]]]


def test_missing_pygambit_is_a_solver_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "pygambit", None)  # import now raises ImportError
    with pytest.raises(SolverError, match="gambit"):
        gambit_equilibria(TABLE6, "enummixed")
