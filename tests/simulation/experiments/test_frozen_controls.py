"""Frozen twins, the policy census, exploration readings and breakdown robot counts."""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from tavc_sched._errors import ModelError
from tavc_sched.simulation.analysis.policies import classify_policy, greedy_policies, policy_census
from tavc_sched.simulation.analysis.stats import learning_effect
from tavc_sched.simulation.backends.queueing.engine import simulate
from tavc_sched.simulation.experiments import running as ex
from tavc_sched.simulation.learners import QLearner
from tavc_sched.simulation.scenario import LearnerSpec, Scenario, load_scenario

# --------------------------------------------------------------------------- the frozen twin


@pytest.mark.parametrize("selection", ["epsilon", "softmax"])
def test_frozen_learner_draws_what_the_learning_one_draws(selection):
    # The same calls on two learners that differ only in alpha: the frozen one (alpha 0)
    # must consume the uniform stream exactly as the learning one, decision by decision,
    # and choose the same until the learning one's argmax first moves.
    # Both streams start from the same seed, so the same position in the stream means the
    # same numbers drawn; the position (block and index) is compared at every decision.
    spec = LearnerSpec(selection=selection, epsilon=0.3, tau=0.05, reward_scale=1.0)
    learn = QLearner(spec, 2, [0], 3)
    frozen = QLearner(replace(spec, alpha=0.0), 2, [0], 3)
    np.testing.assert_array_equal(learn.q_tables()[0], frozen.q_tables()[0])
    start = frozen.q_tables()[0].copy()
    state, diverged = -1, None
    for step in range(400):
        a_l, a_f = learn.choose(0, state), frozen.choose(0, state)
        assert learn._u._i == frozen._u._i and learn._u._buf == frozen._u._buf
        if diverged is None and a_l != a_f:
            diverged = step
        reward = 0.2 if a_l == 0 else 0.1
        learn.observe(0, state, a_l, reward, a_l)
        frozen.observe(0, state, a_l, reward, a_l)
        state = a_l
    np.testing.assert_array_equal(frozen.q_tables()[0], start)  # alpha 0: tables unchanged
    assert diverged is None or diverged >= 1  # never before the first update


def test_frozen_twin_trial_matches_the_learning_trial_until_a_choice_differs():
    base = load_scenario(ex.SCENARIO_DIR / "base.toml")
    learn = simulate(base, 17, hours=2.0)
    frozen = simulate(base, 17, hours=2.0, learner=replace(base.learner, alpha=0.0))
    q0 = learn.q_snapshots[learn.q_snapshots.time_s == 0.0].reset_index(drop=True)
    pd.testing.assert_frame_equal(q0, frozen.q_snapshots[frozen.q_snapshots.time_s == 0.0]
                                  .reset_index(drop=True))
    a = learn.traversals.sort_values(["end_s", "robot"]).reset_index(drop=True)
    b = frozen.traversals.sort_values(["end_s", "robot"]).reset_index(drop=True)
    cols = ["robot", "circuit", "start_s", "end_s"]
    same = (a[cols].head(len(b)) == b[cols].head(len(a))).all(axis=1)
    first_diff = int((~same).idxmax()) if (~same).any() else len(same)
    assert first_diff >= 1  # the first traversal ends before any update
    pd.testing.assert_frame_equal(a[cols].head(first_diff), b[cols].head(first_diff))
    assert first_diff < len(same)  # and learning does change the trajectory eventually
    # The frozen twin's tables never move.
    end = frozen.q_snapshots[frozen.q_snapshots.time_s == frozen.q_snapshots.time_s.max()]
    np.testing.assert_array_equal(end.q.to_numpy(), q0.q.to_numpy())


# --------------------------------------------------------------------------- census


def _log(tables: dict[int, list[list[float]]], times=(0.0,), circuits=("high", "low")):
    rows = []
    for t in times:
        for robot, q in tables.items():
            q = q(t) if callable(q) else q
            for s, row in enumerate(q):
                for a, v in enumerate(row):
                    rows.append((t, robot, s if s < len(circuits) else -1, a, v))
    snaps = pd.DataFrame(rows, columns=["time_s", "robot", "state", "action", "q"])
    return SimpleNamespace(q_snapshots=snaps, meta={"circuits": list(circuits)})


def test_census_classifies_hand_built_tables():
    # Rows: state high, state low, initial state (ignored). Greedy per circuit state:
    # r0 (high, high) dedicated-high; r1 (low, low) dedicated-low; r2 (high, low) stay;
    # r3 (low, high) alternating. The initial-state row never decides the class.
    tables = {
        0: [[0.5, 0.1], [0.4, 0.3], [0.0, 9.0]],
        1: [[0.1, 0.5], [0.3, 0.4], [9.0, 0.0]],
        2: [[0.5, 0.1], [0.3, 0.4], [0.0, 9.0]],
        3: [[0.1, 0.5], [0.4, 0.3], [0.0, 9.0]],
    }
    pol = greedy_policies([_log(tables)], 0.0).set_index("robot")["policy"].to_dict()
    assert pol == {0: "dedicated-high", 1: "dedicated-low", 2: "stay", 3: "alternating"}
    assert classify_policy((2, 2, 2), ("a", "b", "c")) == "dedicated-c"
    assert classify_policy((0, 1, 2), ("a", "b", "c")) == "stay"


def test_census_counts_and_unchanged_against_the_initial_tables():
    # r0 starts "stay" and becomes dedicated-high after 1 h; r1 stays dedicated-low.
    def r0(t):
        return [[0.5, 0.1], [0.3, 0.4] if t < 3600 else [0.6, 0.4], [0.0, 0.0]]

    log = _log({0: r0, 1: [[0.1, 0.5], [0.3, 0.4], [0.0, 0.0]]}, times=(0.0, 1800.0, 7200.0))
    c = policy_census([log], [0.5, 2.0]).pivot(index="time_h", columns="policy", values="robots")
    assert c.loc[0.5, "stay"] == 1 and c.loc[0.5, "unchanged"] == 2
    assert c.loc[2.0, "dedicated-high"] == 1 and c.loc[2.0, "dedicated-low"] == 1
    assert c.loc[2.0, "unchanged"] == 1 and c.loc[2.0, "total"] == 2
    # Initial tables from another log (a continued run): r1 started as "stay" there.
    first = _log({0: r0, 1: [[0.5, 0.1], [0.3, 0.4], [0.0, 0.0]]})
    c2 = policy_census([log], [2.0], initial=[first]).set_index("policy")["robots"]
    assert c2["unchanged"] == 0


# --------------------------------------------------------------------------- learning effect


def test_learning_effect_is_a_paired_signed_rank_test():
    rng = np.random.default_rng(5)
    b = rng.normal(31, 5, 20)
    a = b + rng.normal(2.0, 3.0, 20)          # pairs: a trial and its twin
    e = learning_effect(a, b)
    ref = sps.wilcoxon(a - b, alternative="greater", method="exact").pvalue
    assert e["test"].startswith("Wilcoxon signed-rank")
    assert math.isclose(e["p"], ref) and math.isclose(e["difference"], (a - b).mean())
    assert e["significant"] == (ref < 0.10) and e["n_pairs"] == 20
    assert not learning_effect(b, a)["significant"]  # the claimed direction matters
    # Unpaired, the same numbers are far less clear: the pairing is what the test uses.
    assert sps.ttest_ind(a, b, alternative="greater").pvalue > e["p"]


def test_identical_twins_carry_no_evidence():
    # 17 of 20 trials never changed a choice (zero difference); three rose.
    frozen = np.linspace(28, 34, 20)
    learning = frozen.copy()
    learning[:3] += [4.0, 5.0, 6.0]
    e = learning_effect(learning, frozen)
    assert (e["n_nonzero"], e["n_positive"]) == (3, 3)
    assert e["p"] == 0.125 and not e["significant"]   # 1 of 2^3 sign patterns
    with pytest.raises(ModelError):
        learning_effect(learning, frozen[:-1])       # not pairs


# --------------------------------------------------------------------------- exploration


@pytest.mark.parametrize(("exploration", "expected"), [("uniform", 0.1), ("per-task", 0.2)])
def test_epsilon_readings_non_greedy_probability(exploration, expected):
    # Two circuits, epsilon 0.2: uniform exploration takes the other circuit with
    # probability eps/2 = 0.1; per-task gives each non-greedy circuit eps = 0.2.
    spec = LearnerSpec(epsilon=0.2, exploration=exploration, q_init=(0.0, 0.0))
    lrn = QLearner(spec, 2, [0], rng=9)
    lrn._q[0][0] = [1.0, 0.0]  # greedy in state 0: circuit 0
    n = 40000
    other = sum(lrn.choose(0, 0) for _ in range(n))
    sd = math.sqrt(expected * (1 - expected) / n)
    assert abs(other / n - expected) < 5 * sd


def test_per_task_exploration_needs_room():
    with pytest.raises(Exception, match="per-task"):
        QLearner(LearnerSpec(epsilon=0.6, exploration="per-task"), 3, [0], rng=0)


# --------------------------------------------------------------------------- convergence, gamma 0


def _two_circuit_robot(seed: int) -> pd.DataFrame:
    # One robot, circuits "good" (value 2) and "bad" (value 1) with identical geometry
    # and deterministic times: every traversal takes the same time t wherever it starts,
    # so r(s, good) = 2/t = 2 r(s, bad) (reward_scale 1).
    sc = Scenario.from_mapping({
        "scenario": {"hours": 40.0, "snapshot_minutes": 1.0},
        "circuits": [{"name": "good", "value": 2.0, "source": [1, 1], "sink": [5, 1]},
                     {"name": "bad", "value": 1.0, "source": [1, 1], "sink": [5, 1]}],
        "robots": {"count": 1, "speed": 0.5},
        "learner": {"kind": "q", "epsilon": 0.2, "gamma": 0.0, "alpha": 0.1,
                    "q_init": [0.0, 0.0], "reward_scale": 1.0},
        "queueing": {"distribution": "deterministic",
                     "service": {"good": {"source": 2.0, "sink": 2.0},
                                 "bad": {"source": 2.0, "sink": 2.0}}},
    })
    return simulate(sc, seed)


def test_gamma_zero_robot_converges_to_the_better_circuit_within_the_bound():
    # With gamma = 0 each Q(s, a) is an average of its own rewards: after n updates from 0,
    # Q(s, good) = (2/t)(1 - 0.9^n) and Q(s, bad) < 1/t forever, so state s is greedy for
    # "good" once Q(s, good) had n >= 7 updates (0.9^7 = 0.478 < 1/2) and stays so.
    # Q(good, good) moves on two consecutive "good" choices, Q(bad, good) on "bad" then
    # "good". Exploration picks each circuit with probability >= eps/2 = 0.1 at every
    # decision, so each disjoint pair of decisions is GG, and BG, with probability
    # >= 0.01 whatever happened before. Within K = 3000 pairs (6000 decisions) fewer than
    # 7 such pairs has probability <= P(Binomial(3000, 0.01) < 7) = 1.1e-7 for each: the
    # bound is 6000 decisions.
    bound_pairs = 3000
    assert sps.binom.cdf(6, bound_pairs, 0.01) < 2e-7
    decisions_needed = []
    for seed in range(10):
        log = _two_circuit_robot(seed)
        # Greedy action per snapshot and circuit state (ties to the lower index, as the
        # learner's argmax); "dedicated-good" is "good" in both states.
        q = log.q_snapshots[log.q_snapshots.state >= 0]
        wide = q.pivot_table(index=["time_s", "state"], columns="action", values="q")
        greedy = (wide[1] > wide[0]).astype(int).unstack("state")
        pol = [(t, "dedicated-good" if (row == 0).all() else "other") for t, row in greedy.iterrows()]
        assert pol[-1][1] == "dedicated-good"
        assert greedy_policies([log], pol[-1][0] / 3600.0)["policy"].iloc[0] == "dedicated-good"
        # Early on the policy can be "good" by luck and flip back (Q(s, bad) can still
        # pass a Q(s, good) with fewer than 7 updates); converged is from the last flip on.
        last_other = max((i for i, (_, p) in enumerate(pol) if p != "dedicated-good"), default=-1)
        converged = pol[last_other + 1][0]
        decisions_needed.append(int((log.traversals.end_s <= converged).sum()))
    assert max(decisions_needed) <= 2 * bound_pairs
    # Far inside the bound in practice (the bound is for any history).
    assert np.median(decisions_needed) < 300


# --------------------------------------------------------------------------- breakdown counts


@pytest.mark.parametrize("backend", ["queueing", "spatial"])
def test_every_breakdown_trial_ends_with_five_robots(backend):
    # Base (6 robots), then each breakdown from the same end states: the vacancy and
    # no-vacancy runs and their frozen twins must each hold 5 robots in every trial,
    # whether the removed robot was dedicated, chosen by its last target, or the next
    # to visit the circuit.
    hours = 0.3 if backend == "queueing" else 0.05
    for name in ("vacancy", "no-vacancy"):
        r = ex.run_experiment(name, backend=backend, trials=4, hours=hours, jobs=1, progress=False)
        for run in (name, ex.frozen_name(name)):
            for log in r.logs[run]:
                assert len(log.end_state["robots"]) == 5, (run, log.events)
                assert log.robots["removed_s"].notna().sum() == 1


def test_trial_gaps_are_the_per_trial_q_summary():
    # Oracle: metrics.q_summary of each trial alone (circuit states only), fast minus slow.
    from tavc_sched.simulation.analysis import metrics

    r = ex.run_experiment("heterogeneous", trials=3, hours=1.0, jobs=1, progress=False)
    logs = r.logs["heterogeneous"]
    want = []
    for log in logs:
        q = metrics.q_summary([log], states="circuits")
        gap = q[q["action"] == "high-minus-rest"].set_index("group")["q_mean"]
        want.append(gap["fast"] - gap["slow"])
    np.testing.assert_allclose(ex._trial_gaps(logs, ("fast", "slow")), want, rtol=0, atol=1e-15)
