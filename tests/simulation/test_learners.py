"""Tests of the learners: hand arithmetic, closed-form probabilities, binomial intervals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from layouts import two_circuits
from scipy import stats
from subprocesses import checkout_env

from tavc_sched._errors import ModelError
from tavc_sched.simulation.learners import (
    FixedLearner,
    QLearner,
    RandomLearner,
    WolfPHCLearner,
    make_learner,
    register_learner,
    softmax_probabilities,
)
from tavc_sched.simulation.scenario import LearnerSpec, Scenario


def binomial_ok(successes: int, n: int, p: float, level: float = 0.999) -> bool:
    """Is ``successes`` inside the central ``level`` interval of Binomial(n, p)?"""
    lo, hi = stats.binom.interval(level, n, p)
    return lo <= successes <= hi


def test_q_update_by_hand():
    spec = LearnerSpec(q_init=(0.05, 0.05))  # alpha 0.1, gamma 0.95, scale 1e-3
    lrn = QLearner(spec, 2, [7], rng=0)
    # Traversal of circuit 1 from state 0, 50 s, w = 2000: r = 40 per s, scaled 0.04.
    # target = 0.04 + 0.95 * max(Q[1]) = 0.04 + 0.95 * 0.05 = 0.0875
    # Q[0][1] = 0.05 + 0.1 * (0.0875 - 0.05) = 0.05375
    lrn.observe(7, 0, 1, 2000 / 50, 1)
    q = lrn.q_tables()[7]
    assert q[0, 1] == pytest.approx(0.05375, abs=1e-15)
    assert q[0, 0] == q[1, 0] == q[1, 1] == q[2, 0] == q[2, 1] == 0.05
    # Then from the initial state (-1 = last row) to circuit 0, r = 2200 / 44 = 50 -> 0.05:
    # target = 0.05 + 0.95 * max(Q[0]) = 0.05 + 0.95 * 0.05375 = 0.1010625
    # Q[-1][0] = 0.05 + 0.1 * (0.1010625 - 0.05) = 0.05510625
    lrn.observe(7, -1, 0, 2200 / 44, 0)
    assert lrn.q_tables()[7][2, 0] == pytest.approx(0.05510625, abs=1e-15)


def test_q_init_is_uniform_in_range():
    lrn = QLearner(LearnerSpec(q_init=(-0.1, 0.1)), 2, range(2000), rng=4)
    q = np.concatenate([t.ravel() for t in lrn.q_tables().values()])
    assert q.min() >= -0.1 and q.max() <= 0.1
    # Kolmogorov-Smirnov against U(-0.1, 0.1) (scipy as the independent reference).
    assert stats.kstest(q, stats.uniform(-0.1, 0.2).cdf).pvalue > 0.001


def test_epsilon_greedy_argmax_probability():
    # |A| = 3, eps = 0.3: P(argmax) = 1 - 0.3 + 0.3 / 3 = 0.8, each other 0.1.
    spec = LearnerSpec(epsilon=0.3, q_init=(0.0, 0.0))
    lrn = QLearner(spec, 3, [], rng=11)
    q = np.zeros((4, 3))
    q[1, 2] = 0.5  # state 1: circuit 2 is greedy
    lrn.add_robot(0, {"q": q.tolist()})
    n = 20_000
    picks = np.bincount([lrn.choose(0, 1) for _ in range(n)], minlength=3)
    assert binomial_ok(picks[2], n, 0.8)
    assert binomial_ok(picks[0], n, 0.1) and binomial_ok(picks[1], n, 0.1)


def test_epsilon_zero_is_greedy():
    lrn = QLearner(LearnerSpec(epsilon=0.0), 2, [], rng=1)
    lrn.add_robot(0, {"q": [[0.0, 0.0], [0.0, 0.0], [0.2, -0.3]]})
    assert {lrn.choose(0, -1) for _ in range(200)} == {0}


def test_softmax_probabilities_closed_form():
    # Q = [0.01, 0, 0.005], tau = 0.005 -> weights e^2, e^0, e^1.
    z = math.exp(2) + 1 + math.exp(1)
    p = softmax_probabilities([0.01, 0.0, 0.005], 0.005)
    assert p.tolist() == pytest.approx([math.exp(2) / z, 1 / z, math.exp(1) / z], rel=1e-12)
    # huge values do not overflow
    assert softmax_probabilities([1e6, 0.0], 1e-3).tolist() == [1.0, 0.0]


def test_softmax_choice_frequencies():
    z = math.exp(2) + 1 + math.exp(1)
    expected = [math.exp(2) / z, 1 / z, math.exp(1) / z]
    lrn = QLearner(LearnerSpec(selection="softmax", tau=0.005), 3, [], rng=5)
    lrn.add_robot(0, {"q": [[0.0] * 3] * 3 + [[0.01, 0.0, 0.005]]})
    n = 20_000
    picks = np.bincount([lrn.choose(0, -1) for _ in range(n)], minlength=3)
    # chi-square goodness of fit (scipy) and per-action binomial intervals
    assert stats.chisquare(picks, np.array(expected) * n).pvalue > 0.001
    for a in range(3):
        assert binomial_ok(picks[a], n, expected[a])


def test_random_learner_is_uniform():
    lrn = RandomLearner(LearnerSpec(kind="random"), 2, [0], rng=2)
    n = 10_000
    assert binomial_ok(sum(lrn.choose(0, 0) for _ in range(n)), n, 0.5)
    assert lrn.q_tables() is None


def test_fixed_learner_and_added_robot():
    lrn = FixedLearner(LearnerSpec(kind="fixed", counts=(3, 2)), 2, range(5), rng=0)
    # shortfalls (3,2)->0, (2,2)->0, (1,2)->1, (1,1)->0, (0,1)->1
    assert [lrn.choose(r, -1) for r in range(5)] == [0, 0, 1, 0, 1]
    lrn.remove_robot(0)
    assert [lrn.choose(r, 1) for r in range(1, 5)] == [0, 1, 0, 1]
    lrn.add_robot(9)  # shortfall (1, 0) -> circuit 0
    assert lrn.choose(9, -1) == 0
    lrn.add_robot(10)  # no shortfall: fewest robots, (3, 2) -> circuit 1
    assert lrn.choose(10, -1) == 1


def test_remove_and_restore_q_table():
    lrn = QLearner(LearnerSpec(), 2, [0, 1], rng=3)
    saved = lrn.robot_state(1)
    lrn.remove_robot(1)
    assert set(lrn.q_tables()) == {0}
    lrn.add_robot(1, saved)
    assert lrn.q_tables()[1].tolist() == saved["q"]
    with pytest.raises(ModelError):
        lrn.add_robot(2, {"q": [[0.0]]})
    with pytest.raises(ModelError):
        lrn.add_robot(0)


def test_wolf_phc_steps_by_hand():
    spec = LearnerSpec(kind="wolf-phc", epsilon=0.0, gamma=0.0, q_init=(0.0, 0.0), reward_scale=1.0)
    lrn = WolfPHCLearner(spec, 2, [0], rng=0)
    # 1: Q[-1][0] = 0.1 * 1 = 0.1. C = 1, pi_bar = pi = (.5, .5).
    #    pi.Q = 0.05 = pi_bar.Q -> not winning -> delta_lose 0.04 -> pi = (.54, .46).
    lrn.observe(0, -1, 0, 1.0, 0)
    assert lrn.policy(0, -1) == pytest.approx([0.54, 0.46])
    # 2: Q[-1][1] = 0 (reward 0). C = 2, pi_bar = (.5,.5) + ((.54,.46) - (.5,.5)) / 2 = (.52, .48).
    #    pi.Q = 0.054 > pi_bar.Q = 0.052 -> winning -> delta_win 0.01 -> pi = (.55, .45).
    lrn.observe(0, -1, 1, 0.0, 1)
    assert lrn.policy(0, -1) == pytest.approx([0.55, 0.45])
    # other states untouched
    assert lrn.policy(0, 0) == [0.5, 0.5]


def test_wolf_phc_learns_the_better_arm():
    # Two-armed bandit, arm 1 pays 1, arm 0 pays 0: pi(1) must approach 1.
    spec = LearnerSpec(kind="wolf-phc", epsilon=0.0, gamma=0.0, reward_scale=1.0)
    lrn = make_learner(spec, 2, [0], rng=8)
    for _ in range(500):
        a = lrn.choose(0, -1)
        lrn.observe(0, -1, a, float(a == 1), -1)
    assert lrn.policy(0, -1)[1] > 0.99


def test_registry_plugin_and_validation(tmp_path):
    class Always:
        def __init__(self, spec, n, robots, rng):
            self.k = spec.params.get("circuit", 0)

        def choose(self, robot, state):
            return self.k

        def observe(self, *args):
            pass

        def add_robot(self, robot, state=None):
            pass

        def remove_robot(self, robot):
            pass

        def q_tables(self):
            return None

        def robot_state(self, robot):
            return {"kind": "always"}

    def check(params, file):
        if set(params) - {"circuit"}:
            raise ModelError("only 'circuit'", file=file, key="learner.params")

    register_learner("always-test", Always, validate=check)
    data = {
        "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [5, 1]},
                     {"name": "b", "value": 1.0, "source": [1, 5], "sink": [5, 5]}],
        "robots": {"count": 2, "speed": 0.25},
        "learner": {"kind": "always-test", "params": {"circuit": 1}},
    }
    sc = Scenario.from_mapping(data)
    assert make_learner(sc.learner, 2, [0, 1], rng=0).choose(0, -1) == 1
    data["learner"]["params"] = {"other": 1}
    with pytest.raises(ModelError, match="learner.params"):
        Scenario.from_mapping(data)
    with pytest.raises(ModelError, match="learner.kind"):
        make_learner(LearnerSpec(kind="nope"), 2, [0], rng=0)


def test_wolf_params_validated():
    base = {
        "circuits": [{"name": "a", "value": 1.0, "source": [1, 1], "sink": [5, 1]}],
        "robots": {"count": 1, "speed": 0.25},
    }
    for params in ({"delta_win": 0.05, "delta_lose": 0.01}, {"delta": 0.1}, {"delta_win": -1}):
        with pytest.raises(ModelError, match="learner.params"):
            Scenario.from_mapping({**base, "learner": {"kind": "wolf-phc", "params": params}})
    with pytest.raises(ModelError, match="learner.params"):
        Scenario.from_mapping({**base, "learner": {"kind": "q", "params": {"x": 1}}})


# ---------------------------------------------------------------------------- no silent NaN

BASE_TWO = {
    "circuits": two_circuits(),
    "robots": {"count": 6, "speed": 0.25},
}


def test_a_q_update_that_overflows_stops_naming_reward_scale():
    # r = 2000 / 50 = 40 per s; 40 x 1e308 = inf, so Q[0][1] = 0 + 0.1 (inf - 0) = inf.
    lrn = QLearner(LearnerSpec(q_init=(0.0, 0.0), reward_scale=1e308), 2, [7], rng=0)
    with pytest.raises(ModelError) as info:
        lrn.observe(7, 0, 1, 2000 / 50, 1)
    assert info.value.key == "learner.reward_scale"
    assert "robot 7's Q value became inf (reward 40 per s x reward_scale 1e+308 = inf)" in str(
        info.value)


@pytest.mark.parametrize("how", ["kernel", "python-loop", "spatial"])
def test_no_backend_reports_a_result_from_non_finite_q_tables(how):
    from tavc_sched.simulation.backends.queueing.engine import simulate
    from tavc_sched.simulation.backends.spatial.backend import simulate as spatial

    mapping = {**BASE_TWO, "learner": {"reward_scale": 1e308}}
    sc = Scenario.from_mapping(mapping, file="s.toml")  # validates: the values are finite
    run = {"kernel": lambda: simulate(sc, 1, hours=0.5),
           "python-loop": lambda: simulate(sc, 1, hours=0.5, fast=False),
           "spatial": lambda: spatial(sc, 1, hours=0.1)}[how]
    with pytest.raises(ModelError, match=r"^s\.toml: learner\.reward_scale: robot \d+'s Q "
                                         r"value became (inf|nan)"):
        run()
    # the same trial with the paper's scale runs, and its Q-tables are finite
    ok = sc.with_overrides({"learner.reward_scale": 1e-3})
    assert np.isfinite(simulate(ok, 1, hours=0.5).q_snapshots["q"]).all()


def test_simulate_with_an_overflowing_reward_scale_is_exit_2_naming_the_parameter(tmp_path):
    import subprocess
    import sys

    from tavc_sched.model import model_path

    path = tmp_path / "huge.toml"
    path.write_text(f'extends = "{model_path("scenarios/base.toml").as_posix()}"\n'
                    "[learner]\nreward_scale = 1e308\n")
    proc = subprocess.run([sys.executable, "-m", "tavc_sched", "simulate", str(path),
                           "--hours", "1", "--jobs", "1", "--quiet"],
                          capture_output=True, text=True, timeout=120, env=checkout_env())
    assert proc.returncode == 2, proc.stdout
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith(f"tavc simulate: error: {path}: learner.reward_scale: robot ")
    assert "modal state" not in proc.stdout


@pytest.mark.parametrize("counts", [{"high": 5, "low": 5}, {"high": 1, "low": 1},
                                    {"high": 100, "low": 0}, {"high": 6}])
def test_fixed_counts_must_place_every_robot(counts):
    mapping = {**BASE_TWO, "learner": {"kind": "fixed", "counts": counts}}
    total = sum(counts.values())
    if total == 6:  # {"high": 6}: low left out gets 0, 6 + 0 = 6 robots
        assert Scenario.from_mapping(mapping).learner.counts == (6, 0)
        return
    with pytest.raises(ModelError) as info:
        Scenario.from_mapping(mapping, file="s.toml")
    assert info.value.key == "learner.counts" and info.value.file == "s.toml"
    assert f"counts place {total} robots" in str(info.value)
    assert "the scenario has 6" in str(info.value)
