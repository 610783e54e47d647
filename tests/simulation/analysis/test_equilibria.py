"""Equilibria of a scenario (issue 28, item 5): the argument of the paper's §7.2, computed.

The payoffs are measured by pinned simulation; these tests check them against hand
arithmetic (deterministic times), against the slot-value model of ``tavc_sched.games.slots``
where both apply, and on the paper's heterogeneous scenario.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from cli_helpers import cli_json

from tavc_sched._errors import ModelError, TooLargeError
from tavc_sched.cli import main
from tavc_sched.games import exact_potential, pure_equilibria, response_graph
from tavc_sched.games.response_graph import has_finite_improvement_property
from tavc_sched.games.slots import (
    equilibrium_allocations,
    frequencies_from_times,
    optimal_allocation,
)
from tavc_sched.model import model_path
from tavc_sched.simulation.analysis.equilibria import (
    allocation_states,
    count_states,
    pinned_scenario,
    robot_classes,
    scenario_equilibria,
)
from tavc_sched.simulation.backends.queueing.engine import simulate
from tavc_sched.simulation.learners import LearnerSpec, PinnedLearner, make_learner
from tavc_sched.simulation.scenario import Scenario, load_scenario
from tavc_sched.simulation.theory.queueing_model import completion_frequencies

HETEROGENEOUS = model_path("scenarios/heterogeneous.toml")
BASE = model_path("scenarios/base.toml")


def tiny(robots: int = 2, values: tuple[float, float] = (250.0, 170.0)) -> Scenario:
    """Two identical circuits, identical robots at 0.5 m/s, deterministic times.

    Each leg is 5 m between the points less the 1 m reach = 4 m: 8 s at 0.5 m/s alone.
    Services are 2 s at the reference speed 0.25 m/s, so 1 s at 0.5 m/s. Congestion
    beta = 0.5: two robots on one leg each progress at 1 / (8 * 1.5) of the leg per s.
    """
    return Scenario.from_mapping({
        "scenario": {"name": "tiny", "seed": 3},
        "circuits": [{"name": "a", "value": values[0], "source": [1, 1], "sink": [6, 1]},
                     {"name": "b", "value": values[1], "source": [1, 6], "sink": [6, 6]}],
        "robots": {"count": robots, "speed": 0.5},
        "queueing": {"distribution": "deterministic", "congestion": 0.5,
                     "service": {"a": {"source": 2.0, "sink": 2.0},
                                 "b": {"source": 2.0, "sink": 2.0}}}})


# --------------------------------------------------------------------------- hand arithmetic

def test_two_robots_deterministic_times_by_hand():
    # One robot alone on a circuit: leg 8 + service 1 + leg 8 + service 1 = T1 = 18 s.
    # Two robots on one circuit: both leave the sink at 0 and share the leg (rate 1/12
    # each), arrive together at 12 s; one is served 12-13, the other waits, 13-14. From
    # then on the follower runs S = 1 s behind: on each leg the leader is alone for 1 s
    # (1/8 of the leg), both share it for the remaining 7/8 at 1.5x the time (10.5 s),
    # then the follower is alone for its last 1 s; each leg takes 1 + 10.5 = 11.5 s and
    # each robot arrives at a target just as the other leaves it, so nobody waits:
    # T2 = 2 x 11.5 + 2 x 1 = 25 s per traversal, in steady state (the warm-up drops
    # the first, longer, traversals).
    # Payoffs E[w/t] = w/T (every traversal takes the same time):
    #   2:0  a: 250/25 = 10.0          (b empty)
    #   1:1  a: 250/18 = 13.889        b: 170/18 = 9.444
    #   0:2  b: 170/25 = 6.8
    # Throughput (value per hour) = sum n w 3600 / T:
    #   2:0  2 x 250 x 144 = 72,000;  1:1 (250 + 170) x 200 = 84,000;  0:2 2 x 170 x 144 = 48,960
    # Deviations: at 1:1 the robot on b moving to a gets 10.0 > 9.444 (+5/9): 1:1 is not
    # an equilibrium though it is the optimum. At 2:0 a robot moving to b gets 9.444 <
    # 10 (-5/9): the only equilibrium. 0:2: moving to a earns 13.889 > 6.8.
    # PoA = PoS = 84,000 / 72,000 = 7/6.
    r = scenario_equilibria(tiny(), trials=2, hours=1.0)
    assert r.labels == ["2:0", "1:1", "0:2"]
    pay = {(r.labels[s], r.circuits[k]): r.payoffs[s][0][k].mean
           for s in range(3) for k in range(2) if r.payoffs[s][0][k] is not None}
    expected = {("2:0", "a"): 10.0, ("1:1", "a"): 250 / 18, ("1:1", "b"): 170 / 18,
                ("0:2", "b"): 6.8}
    assert pay == pytest.approx(expected, rel=1e-9)
    assert [t.mean for t in r.throughput] == pytest.approx([72_000, 84_000, 48_960], rel=1e-9)
    assert [r.labels[s] for s in r.equilibria] == ["2:0"]
    assert r.labels[r.optimum] == "1:1"
    assert r.price_of_anarchy == pytest.approx(7 / 6) and r.price_of_stability == pytest.approx(7 / 6)
    (dev,) = [d for d in r.deviations if r.labels[d.state] == "1:1" and r.circuits[d.source] == "b"]
    assert dev.profitable and dev.gain.mean == pytest.approx(10 - 170 / 18)
    assert r.labels[dev.to_state] == "2:0"


def test_the_game_is_a_game_of_the_games_part():
    r = scenario_equilibria(tiny(), trials=2, hours=1.0)
    g = r.game
    assert g.n_players == 2 and g.shape == (2, 2)
    assert g.payoff((0, 1)) == pytest.approx((250 / 18, 170 / 18))
    assert pure_equilibria(g) == [(0, 0)]
    assert exact_potential(g) is not None            # identical robots: a congestion game
    assert has_finite_improvement_property(g)
    assert response_graph(g).number_of_nodes() == 4


# --------------------------------------------------------------------------- slots agreement

def test_equilibria_agree_with_slot_values_for_identical_robots():
    # Deterministic times: E[w/t] = w / E[t] = w c[k, n] / n, the average reward of the
    # slot model, so its equilibria and optimum are ours. c[k, n] comes from the measured
    # traversal times with n robots on circuit k (circuits do not interact).
    sc = tiny(robots=3, values=(300.0, 170.0))
    r = scenario_equilibria(sc, trials=2, hours=1.0)
    t = np.zeros((2, 3))          # t[k, n-1]: seconds per traversal with n robots on k
    for s, counts in enumerate(r.states):
        for k, n in enumerate(counts[0]):
            if n:
                t[k, n - 1] = r.values[k] / r.payoffs[s][0][k].mean       # T = w / (w/T)
    c = frequencies_from_times(t)
    w = list(r.values)
    slot_eq = equilibrium_allocations(c, w, 3)
    assert sorted(r.states[s][0] for s in r.equilibria) == sorted(slot_eq)
    assert r.states[r.optimum][0] == optimal_allocation(c, w, 3).counts


def test_mva_side_agrees_with_slot_values_on_the_base_scenario():
    # The MVA payoffs are w / E[t] by exact MVA: the average rewards w c[k,n]/n of the slot
    # model with c from completion_frequencies (the same MVA), so equilibria and optimum
    # must be the slot model's exactly.
    sc = load_scenario(BASE)
    r = scenario_equilibria(sc, trials=2, hours=2.0)
    c = completion_frequencies(sc, 6)
    w = list(r.values)
    assert sorted(r.states[s][0] for s in r.mva["equilibria"]) == sorted(
        equilibrium_allocations(c, w, 6))
    assert r.states[r.mva["optimum"]][0] == optimal_allocation(c, w, 6).counts
    assert r.mva["exact"]


# --------------------------------------------------------------------------- the paper's case

def test_heterogeneous_three_fast_on_high_is_optimal_but_not_an_equilibrium():
    sc = load_scenario(HETEROGENEOUS)
    assert count_states(sc) == 16
    r = scenario_equilibria(sc)                     # the command's defaults: 8 x 20 h
    assert r.labels[r.optimum] == "3:0"
    assert r.optimum not in r.equilibria
    slow = [c.name for c in r.classes].index(sc.robots[-1].group)
    (move,) = [d for d in r.deviations if d.state == r.optimum and d.profitable]
    assert move.robot_class == slow and r.labels[move.to_state] == "3:1"
    assert move.gain.low > 0                        # the whole 90 % interval is a gain
    # What this computation finds (and the audit found): three equilibria, none optimal.
    assert sorted(r.labels[s] for s in r.equilibria) == ["0:3", "1:2", "2:1"]
    assert r.price_of_anarchy > r.price_of_stability > 1.0
    # The game of the games part says the same, profile by profile.
    eq_states = {r.labels[s] for s in r.equilibria}
    robots_per_state = {}
    for profile in pure_equilibria(r.game):
        fast_high = sum(1 for i, k in enumerate(profile) if k == 0 and sc.robots[i].group
                        == sc.robots[0].group)
        slow_high = sum(1 for i, k in enumerate(profile) if k == 0) - fast_high
        robots_per_state.setdefault(f"{fast_high}:{slow_high}", 0)
        robots_per_state[f"{fast_high}:{slow_high}"] += 1
    assert set(robots_per_state) == eq_states
    assert robots_per_state == {"2:1": 9, "1:2": 9, "0:3": 1}


def test_states_up_to_interchangeable_robots():
    assert count_states(load_scenario(BASE)) == 7
    assert [c.name for c in robot_classes(load_scenario(HETEROGENEOUS))] == [
        load_scenario(HETEROGENEOUS).robots[0].group, load_scenario(HETEROGENEOUS).robots[-1].group]
    with pytest.raises(TooLargeError, match="allocation states"):
        allocation_states(load_scenario(model_path("scenarios/spatial_large.toml")))


# --------------------------------------------------------------------------- the pinned learner

def test_pinned_learner_holds_each_robot_on_its_circuit():
    sc = pinned_scenario(load_scenario(HETEROGENEOUS), [1, 0, 1, 0, 0, 1])
    log = simulate(sc, 5, hours=1.0)
    by_robot = log.traversals.groupby("robot")["circuit"].unique()
    assert {r: list(v) for r, v in by_robot.items()} == {0: [1], 1: [0], 2: [1], 3: [0],
                                                          4: [0], 5: [1]}
    lrn = make_learner(sc.learner, 2, range(6), rng=0)
    assert isinstance(lrn, PinnedLearner) and lrn.kernel_kind() == "fixed"


def test_pinned_learner_checks_its_params():
    with pytest.raises(ModelError, match=r"learner\.params\.circuits\[1\]"):
        PinnedLearner(LearnerSpec(kind="pinned", params={"circuits": [0, 2]}), 2, [0, 1], rng=0)
    with pytest.raises(ModelError, match="learner.params.counts"):
        make_learner(LearnerSpec(kind="pinned", params={"counts": [1]}), 2, [0], rng=0)


# --------------------------------------------------------------------------- the command

def test_json_keys(capsys):
    data = cli_json(capsys, ["equilibria", str(HETEROGENEOUS), "--trials", "2", "--hours", "2",
                             "--json"])
    assert {"optimum", "equilibria", "deviations", "price_of_anarchy", "price_of_stability",
            "payoffs", "states", "backend", "trials", "hours", "mva", "game"} <= set(data)
    assert data["backend"] == "queueing" and data["trials"] == 2 and data["hours"] == 2.0
    assert len(data["states"]) == 16 and data["optimum"]["state"] in {s["state"] for s in data["states"]}
    dev = data["deviations"][0]
    assert {"state", "to_state", "class", "from", "to", "gain", "profitable"} <= set(dev)
    assert set(dev["gain"]) == {"mean", "ci", "trials"}
    assert data["mva"]["payoff"].startswith("w/E[t]")


def test_human_output_fits_100_columns(capsys):
    assert main(["equilibria", str(HETEROGENEOUS), "--trials", "2", "--hours", "1"]) == 0
    out = capsys.readouterr().out
    assert max(len(line) for line in out.splitlines()) <= 100
    assert "NOT an equilibrium" in out or "an equilibrium" in out


@pytest.mark.parametrize("argv, says", [
    (["no/such/file.toml"], "no/such/file.toml"),
    ([str(model_path("paper/table5.toml"))], "table5.toml"),
    ([str(model_path("scenarios/spatial_large.toml"))], "allocation states"),
    ([str(BASE), "--hours", "1", "--warmup", "1"], "--warmup"),
    ([str(BASE), "--trials", "0"], "--trials"),
    ([str(BASE), "--backend", "warp"], "--backend"),
])
def test_bad_input_exits_2_with_a_clear_message(argv, says, capsys):
    assert main(["equilibria", *argv]) == 2
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err


def test_ctrl_c_exits_130(monkeypatch, capsys):
    import tavc_sched.simulation.analysis.equilibria as eq

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(eq, "scenario_equilibria", interrupted)
    assert main(["equilibria", str(BASE)]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "interrupted" in err[0]


def test_json_is_standard_and_reproducible(capsys, tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(
        '[scenario]\nname = "tiny"\nseed = 3\n'
        '[[circuits]]\nname = "a"\nvalue = 250.0\nsource = [1, 1]\nsink = [6, 1]\n'
        '[[circuits]]\nname = "b"\nvalue = 170.0\nsource = [1, 6]\nsink = [6, 6]\n'
        '[robots]\ncount = 2\nspeed = 0.5\n'
        '[queueing]\ndistribution = "deterministic"\ncongestion = 0.5\n'
        '[queueing.service.a]\nsource = 2.0\nsink = 2.0\n'
        '[queueing.service.b]\nsource = 2.0\nsink = 2.0\n', encoding="utf-8")
    assert load_scenario(path) == tiny()
    argv = ["equilibria", str(path), "--trials", "2", "--hours", "0.5", "--json"]
    first = cli_json(capsys, argv)
    assert cli_json(capsys, argv) == first
    assert first["price_of_anarchy"] == pytest.approx(7 / 6)
    json.dumps(first, allow_nan=False)
    assert math.isclose(first["optimum"]["throughput"]["mean"], 84_000)
