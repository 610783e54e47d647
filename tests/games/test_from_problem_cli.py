import itertools

import numpy as np
import pytest
from cli_helpers import cli_json

from tavc_sched._errors import ModelError
from tavc_sched.cli import main
from tavc_sched.games.from_problem import game_from_problem
from tavc_sched.model import load_problem, model_path, problem_from_mapping

# Heterogeneous sc (interaction kind "machine_count"): three robots whose times differ per
# robot, class and load, and unequal class values, so the vectorised branch of
# game_from_problem is checked entry by entry against the class_time loop below.
MACHINE_COUNT = {
    "problem": {"name": "machine_count_3x2"},
    "machines": [{"name": "fast"}, {"name": "mid"}, {"name": "slow"}],
    "classes": [{"name": "high", "value": 3.0}, {"name": "low", "value": 2.0}],
    "interaction": {
        "kind": "machine_count",
        "times": {
            "high": {"fast": [1.0, 1.5, 2.5], "mid": [1.2, 1.4, 3.0], "slow": [2.0, 2.2, 4.0]},
            "low": {"fast": [1.1, 1.3, 1.9], "mid": [1.6, 2.5, 2.6], "slow": [1.7, 1.8, 3.5]},
        },
    },
}


def _problem(name):
    if name == "inline:machine_count":
        p = problem_from_mapping(MACHINE_COUNT)
        assert p.interaction.kind == "machine_count"
        return p
    return load_problem(model_path(name))


def _loop_game(problem, payoff, idle=False):
    """Oracle: call problem.class_time for every profile and robot."""
    strat = list(range(problem.K)) + ([None] if idle else [])
    m = problem.m
    out = np.zeros((m,) + (len(strat),) * m)
    for prof in itertools.product(range(len(strat)), repeat=m):
        alloc = tuple(strat[s] for s in prof)
        for j, k in enumerate(alloc):
            if k is None:
                continue
            g = problem.class_time(k, j, alloc)
            out[(j, *prof)] = g if payoff == "cost" else problem.values[k] / g
    return out


@pytest.mark.parametrize("name", ["paper/table5.toml", "paper/table6.toml", "paper/eq14.toml",
                                  "teaching/circuits_cn.toml", "teaching/synergy.toml",
                                  "inline:machine_count"])
@pytest.mark.parametrize("payoff", ["reward", "cost"])
def test_vectorised_game_matches_class_time_loop(name, payoff):
    p = _problem(name)
    g = game_from_problem(p, payoff)
    assert np.allclose(g.payoffs, _loop_game(p, payoff))
    assert g.maximize == (payoff == "reward")


def test_idle_strategy_and_cost_refusal():
    p = load_problem(model_path("teaching/circuits_cn.toml"))
    g = game_from_problem(p, "reward", idle=True)
    assert g.strategy_names[0][-1] == "idle" and np.allclose(g.payoffs, _loop_game(p, "reward", idle=True))
    with pytest.raises(ModelError):
        game_from_problem(p, "cost", idle=True)


_json = cli_json


def test_cli_nash_table5(capsys):
    d = _json(capsys, ["nash", str(model_path("paper/table5.toml")), "--payoff", "cost", "--json"])
    assert [e["profile"] for e in d["pure_equilibria"]] == [["k2", "k2"]]
    assert d["pure_equilibria"][0]["welfare"] == 8
    assert d["social_optimum"]["welfare"] == 6
    assert d["price_of_anarchy"] == pytest.approx(4 / 3)
    assert "prisoners_dilemma" in d["classification"]["labels"]
    assert d["cycles"] == [] and d["potential"]["exact"]
    assert d["stochastically_stable"]["profiles"] == [["k2", "k2"]]
    for key in ("mixed_equilibria", "price_of_stability"):
        assert key in d


def test_cli_nash_table6(capsys):
    d = _json(capsys, ["nash", str(model_path("paper/table6.toml")), "--payoff", "cost", "--json"])
    assert d["pure_equilibria"] == [] and len(d["cycles"]) == 1 and len(d["cycles"][0]) == 4
    assert [m["strategies"] for m in d["mixed_equilibria"]] == [[{"k1": "1/2", "k2": "1/2"}] * 2]
    assert d["price_of_anarchy"] is None


def test_cli_slots_and_vacancy(capsys):
    d = _json(capsys, ["slots", str(model_path("teaching/circuits_cn.toml")), "--robots", "6",
                       "--remove", "high", "--json"])
    assert d["slot_optimal"]["state"] == "3:3"
    assert d["removal"]["vacancy"] and d["removal"]["optimal_moves"] == ["low -> high"]
    d = _json(capsys, ["slots", str(model_path("teaching/circuits_cn.toml")), "--robots", "6",
                       "--remove", "low", "--json"])
    assert not d["removal"]["vacancy"]


def test_cli_design_rewards(capsys):
    d = _json(capsys, ["design-rewards", str(model_path("teaching/circuits_cn.toml")), "--target", "3:3", "--json"])
    assert d["current_values_make_equilibrium"]
    lo, hi = d["ratio_ranges"]["high/low"]
    # circuits_cn: t = 55, 58, 63, 72 s -> ratio in [63/72, 72/63]
    assert lo == pytest.approx(63 / 72, rel=1e-6) and hi == pytest.approx(72 / 63, rel=1e-6)


def test_cli_response_graph_png(tmp_path, capsys):
    out = tmp_path / "g.png"
    assert main(["response-graph", str(model_path("paper/table6.toml")), "--out", str(out), "--payoff", "cost"]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_errors_are_one_line_exit_2(capsys):
    assert main(["design-rewards", str(model_path("paper/table5.toml")), "--target", "5:5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--target" in err[0]
    assert main(["slots", str(model_path("paper/table5.toml")), "--robots", "2"]) == 2


def test_cli_nash_epsilon_and_text(capsys):
    # within 1 time unit every profile of Table 5 is an epsilon-equilibrium
    d = _json(capsys, ["nash", str(model_path("paper/table5.toml")), "--payoff", "cost", "--epsilon", "1", "--json"])
    assert d["n_pure_equilibria"] == 4
    # the welfare ratios stay those of exact equilibria
    assert d["price_of_anarchy"] == pytest.approx(4 / 3)
    assert main(["nash", str(model_path("paper/table6.toml")), "--payoff", "cost"]) == 0
    out = capsys.readouterr().out
    assert "no pure equilibrium" in out and "m1 mixes k1 1/2, k2 1/2" in out
