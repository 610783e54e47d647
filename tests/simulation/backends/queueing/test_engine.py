"""Tests of the queueing discrete-event engine against hand arithmetic and exact oracles."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from ctmc_oracle import ctmc_oracle
from scipy import stats

from tavc_sched._errors import ModelError
from tavc_sched.simulation.backends.queueing.engine import run_seeds, simulate
from tavc_sched.simulation.scenario import Scenario

# One circuit whose legs are 5 m apart, i.e. 4 m effective with the default 1 m reach.
LINE = {"name": "a", "value": 100.0, "source": [6.0, 1.0], "sink": [1.0, 1.0]}


def scenario(robots, *, queueing, circuits=(LINE,), events=(), learner=None, hours=1.0):
    data = {
        "scenario": {"hours": hours, "snapshot_minutes": 0.0},
        "circuits": [dict(c) for c in circuits],
        "robots": robots,
        "queueing": queueing,
        "events": list(events),
    }
    if learner is not None:
        data["learner"] = learner
    return Scenario.from_mapping(data)


def visit_times(log, robot, target):
    v = log.visits
    return v[(v.robot == robot) & (v.target == target)].time_s.tolist()


# --------------------------------------------------------------------------- rate semantics


DET_CONGESTED = {
    "distribution": "deterministic",
    "congestion": 1.0,
    "service": {"a": {"source": 2.0, "sink": 2.0}},
}
A_AND_B = [{"name": "A", "speed": 0.5}, {"name": "B", "speed": 0.25}]


def test_rate_semantics_hand_example():
    # Leg 4 m. A (0.5 m/s): base 8 s per leg, services 2 * 0.25/0.5 = 1 s.
    # B (0.25 m/s): base 16 s per leg, services 2 s. beta = 1: two on a leg -> rate 1/2.
    # t=0: both on leg sink->source. A needs 8 base-s at 1/2 -> leaves at 16; B has
    #      done 8 of 16 by then, alone for the last 8 -> leaves at 24.
    # A: source 16-17, leg source->sink alone 17-25, sink 25-26 (traversal 0..26).
    # B: source 24-26, enters leg source->sink at 26 (16 base-s).
    # A: leg sink->source alone 26-34, source 34-35, enters source->sink at 35.
    #    By 35 B has done 9, remaining 7; A remaining 8; both at rate 1/2.
    #    B leaves at 35 + 14 = 49; A has done 7 by then, alone for 1 -> leaves at 50.
    # B: sink 49-51 (traversal 0..51). A arrives at the busy sink at 50, waits (FCFS),
    #    served 51-52 (traversal 26..52).
    log = simulate(scenario(A_AND_B, queueing=DET_CONGESTED), 1, hours=52.5 / 3600)
    # Visits are logged when the pick-up or delivery completes.
    assert visit_times(log, 0, "source") == pytest.approx([17, 35])
    assert visit_times(log, 0, "sink") == pytest.approx([26, 52])
    assert visit_times(log, 1, "source") == pytest.approx([26])
    assert visit_times(log, 1, "sink") == pytest.approx([51])
    tr = log.traversals.sort_values(["robot", "start_s"])
    assert tr.robot.tolist() == [0, 0, 1]
    assert tr.start_s.tolist() == pytest.approx([0, 26, 0])
    assert tr.end_s.tolist() == pytest.approx([26, 52, 51])
    # reward = w / t with w = 100
    assert tr.reward.tolist() == pytest.approx([100 / 26, 100 / 26, 100 / 51])


def test_removal_on_a_congested_leg_speeds_up_the_other_robot():
    # As above, but A breaks down at t = 8 while both are on the first leg (n = 2).
    # By then B has done 8 * 1/2 = 4 of its 16 base-s; alone for 12 -> source at 20,
    # service 2 s -> source visit at 22.
    sc = scenario(
        A_AND_B,
        queueing=DET_CONGESTED,
        events=[{"at_hours": 8 / 3600, "kind": "remove_robot", "robot": "A"}],
    )
    log = simulate(sc, 1, hours=23 / 3600)
    assert visit_times(log, 1, "source") == pytest.approx([22])
    assert log.visits[log.visits.robot == 0].empty
    assert log.robots.set_index("name").loc["A", "removed_s"] == pytest.approx(8)
    assert log.events[["kind", "robot"]].values.tolist() == [["remove_robot", 0]]
    assert [r["name"] for r in log.end_state["robots"]] == ["B"]


# --------------------------------------------------------------------------- FCFS


FCFS_Q = {"distribution": "deterministic", "service": {"a": {"source": 20.0, "sink": 1.0}}}
THREE = [{"name": "r1", "speed": 1.0}, {"name": "r2", "speed": 0.8}, {"name": "r3", "speed": 0.5}]


def test_fcfs_order_at_a_target():
    # Leg 4 m: arrivals at the source at 4, 5, 8 s. Source service 20 * 0.25 / v:
    # 5, 6.25, 10 s. FCFS: r1 4-9, r2 9-15.25, r3 15.25-25.25.
    log = simulate(scenario(THREE, queueing=FCFS_Q), 1, hours=26 / 3600)
    src = log.visits[log.visits.target == "source"]
    assert src.robot.tolist() == [0, 1, 2]
    assert src.time_s.tolist() == pytest.approx([9, 15.25, 25.25])


def test_removal_in_service_starts_the_next_robot():
    # r1 is in service 4-9 and breaks down at 6: r2 starts at 6 (6.25 s) -> 12.25,
    # then r3 (10 s) -> 22.25. r1 never completes its pick-up.
    sc = scenario(
        THREE,
        queueing=FCFS_Q,
        events=[{"at_hours": 6 / 3600, "kind": "remove_robot", "robot": "r1"}],
    )
    log = simulate(sc, 1, hours=23 / 3600)
    src = log.visits[log.visits.target == "source"]
    assert src.robot.tolist() == [1, 2]
    assert src.time_s.tolist() == pytest.approx([12.25, 22.25])


def test_removal_from_a_queue():
    # r2 waits in the queue (arrived 5, r1 served until 9) and breaks down at 7:
    # r3 (arrived 8) is next after r1: 9-19.
    sc = scenario(
        THREE,
        queueing=FCFS_Q,
        events=[{"at_hours": 7 / 3600, "kind": "remove_robot", "robot": "r2"}],
    )
    log = simulate(sc, 1, hours=20 / 3600)
    src = log.visits[log.visits.target == "source"]
    assert src.robot.tolist() == [0, 2]
    assert src.time_s.tolist() == pytest.approx([9, 19])


# --------------------------------------------------------------------------- against closed forms / CTMC


def _ctmc_throughput(n, d_leg, s_src, s_snk, beta):
    """Completions per second of the 4-station cyclic network (leg, source, leg, sink) by
    solving its CTMC directly (``ctmc_oracle.py``, independent of MVA): the legs are
    load-dependent, rate ``n / (D (1 + beta (n - 1)))``, the targets FCFS."""
    cyclic = np.roll(np.eye(4), 1, axis=1)   # station i -> i + 1
    speed_up = lambda k: k / (1 + beta * (k - 1))  # noqa: E731
    thr, _, _ = ctmc_oracle(["ld", "fcfs", "ld", "fcfs"], [[d_leg], [s_src], [d_leg], [s_snk]],
                            [cyclic], [n], alphas={0: speed_up, 2: speed_up})
    return float(thr[0])


def _replicated_rate(sc, seeds, warmup_h, hours):
    """Completions per hour after a warm-up, one value per independent replication."""
    out = []
    for log in run_seeds(sc, seeds, hours=hours):
        late = log.traversals[log.traversals.end_s > warmup_h * 3600]
        out.append(len(late) / (hours - warmup_h))
    return np.array(out)


def _ci_contains(samples, value, level=0.99):
    m, s, n = samples.mean(), samples.std(ddof=1), len(samples)
    half = stats.t.ppf(0.5 + level / 2, n - 1) * s / math.sqrt(n)
    return abs(m - value) <= half, (m, half)


def test_single_robot_throughput_closed_form():
    # One robot at 0.4 m/s, exponential times, no queueing possible:
    # mean cycle = 4/0.4 + 10*0.25/0.4 + 4/0.4 + 8*0.25/0.4 = 10 + 6.25 + 10 + 5 = 31.25 s
    # c = 3600 / 31.25 = 115.2 completions per hour.
    q = {"distribution": "exponential", "service": {"a": {"source": 10.0, "sink": 8.0}}}
    sc = scenario([{"name": "x", "speed": 0.4}], queueing=q)
    rates = _replicated_rate(sc, range(12), warmup_h=0.0, hours=5.0)
    ok, (m, half) = _ci_contains(rates, 115.2)
    assert ok, f"simulated {m:.2f} +- {half:.2f} per hour, closed form 115.2"


@pytest.mark.parametrize("beta", [0.0, 0.5])
def test_three_robots_match_exact_ctmc(beta):
    # Three robots at 0.25 m/s: leg D = 4 / 0.25 = 16 s, services 10 s and 8 s.
    q = {
        "distribution": "exponential",
        "congestion": beta,
        "service": {"a": {"source": 10.0, "sink": 8.0}},
    }
    sc = scenario({"count": 3, "speed": 0.25}, queueing=q)
    exact = 3600 * _ctmc_throughput(3, 16.0, 10.0, 8.0, beta)
    rates = _replicated_rate(sc, range(100, 116), warmup_h=0.5, hours=8.0)
    ok, (m, half) = _ci_contains(rates, exact)
    assert ok, f"simulated {m:.2f} +- {half:.2f} per hour, CTMC {exact:.2f}"


def test_ctmc_oracle_agrees_with_mva():
    # Second method for the oracle itself: the MVA engineer's completion_frequencies.
    qm = pytest.importorskip("tavc_sched.simulation.theory.queueing_model")
    q = {"distribution": "exponential", "congestion": 0.5, "service": {"a": {"source": 10.0, "sink": 8.0}}}
    sc = scenario({"count": 3, "speed": 0.25}, queueing=q)
    c = qm.completion_frequencies(sc, 3)
    expected = [3600 * _ctmc_throughput(n, 16.0, 10.0, 8.0, 0.5) for n in (1, 2, 3)]
    assert c[0, 1:] == pytest.approx(expected, rel=1e-9)


def test_lognormal_single_robot_mean_traversal():
    # cv 0.5 lognormal, one robot at 0.25 m/s: mean traversal = 16 + 10 + 16 + 8 = 50 s.
    # Independent traversals -> a t interval on the mean duration.
    q = {"distribution": "lognormal", "cv": 0.5, "service": {"a": {"source": 10.0, "sink": 8.0}}}
    sc = scenario([{"name": "x", "speed": 0.25}], queueing=q)
    d = simulate(sc, 3, hours=10.0).traversals.duration_s.to_numpy()
    ok, (m, half) = _ci_contains(d, 50.0)
    assert ok, f"mean {m:.3f} +- {half:.3f} s, expected 50"
    # the traversal's cv: sum of independent parts with cv 0.5 -> sd = 0.5 * sqrt(16^2+10^2+16^2+8^2)
    assert d.std(ddof=1) == pytest.approx(0.5 * math.sqrt(16**2 + 10**2 + 16**2 + 8**2), rel=0.1)


# --------------------------------------------------------------------------- two circuits, events, continuation


TWO = (
    {"name": "high", "value": 2200.0, "source": [2.0, 6.0], "sink": [2.5, 1.5]},
    {"name": "low", "value": 2000.0, "source": [10.0, 6.0], "sink": [9.5, 1.5]},
)
LOGNORMAL = {"distribution": "lognormal", "cv": 0.3, "congestion": 0.2}


def paper_like(**kw):
    return scenario({"count": 6, "speed": 0.25}, queueing=LOGNORMAL, circuits=TWO, **kw)


def test_same_seed_same_log_and_different_seed_differs():
    sc = paper_like()
    a, b, c = simulate(sc, 11, hours=1.0), simulate(sc, 11, hours=1.0), simulate(sc, 12, hours=1.0)
    for name in ("robots", "visits", "traversals", "q_snapshots", "events"):
        pd.testing.assert_frame_equal(getattr(a, name), getattr(b, name))
    assert a.end_state == b.end_state
    assert not a.traversals.equals(c.traversals)


def _initial_policies(sc, seed):
    # Oracle for the breakdown rule: the same trial without events. Its time-0 Q snapshot
    # holds every robot's initial table (the learner's stream is its own, so the event's
    # draw from the timing stream does not change the tables).
    from tavc_sched.simulation.analysis.policies import greedy_policies

    plain = simulate(sc.with_overrides({"events": []}), seed, hours=0.01)
    pol = greedy_policies([plain], 0.0)
    return dict(zip(pol.robot, pol.policy, strict=True))


def test_remove_by_circuit_prefers_robots_dedicated_to_it():
    # Robots start round-robin: r1, r3, r5 (ids 0, 2, 4) at the high sink, ids 1, 3, 5 at
    # the low sink. The breakdown draws from robots whose greedy policy is dedicated to
    # "low"; only when there is none from those whose last target was on "low".
    ev = [{"at_hours": 0.0, "kind": "remove_robot", "circuit": "low"}]
    removed, rules = set(), set()
    # P(no robot dedicated to "low") = (3/4)^6 = 0.18 per seed: 30 seeds see both cases.
    for seed in range(30):
        sc = paper_like(events=ev)
        policies = _initial_policies(sc, seed)
        dedicated = {r for r, p in policies.items() if p == "dedicated-low"}
        log = simulate(sc, seed, hours=0.1)
        r = int(log.events.robot.iloc[0])
        removed.add(r)
        if dedicated:
            assert r in dedicated
            assert "(dedicated)" in log.events.detail.iloc[0]
        else:
            assert r in (1, 3, 5)
            assert "last target" in log.events.detail.iloc[0]
        rules.add(bool(dedicated))
        assert r not in log.q_snapshots.robot.unique()
        assert r not in log.traversals.robot.unique()
        assert len(log.end_state["robots"]) == 5
    assert len(removed) > 1  # it is a random choice
    assert rules == {True, False}  # both branches of the rule were exercised


def test_breakdown_with_nobody_on_the_circuit_takes_the_next_visitor():
    # Random robots, all starting at the high sink: nobody is dedicated to "low" or has
    # visited it, so the breakdown waits for the first robot to visit a "low" target.
    robots = [{"name": f"r{i}", "speed": 0.25, "start": "high"} for i in range(4)]
    ev = [{"at_hours": 0.0, "kind": "remove_robot", "circuit": "low"}]
    sc = scenario(robots, queueing=LOGNORMAL, circuits=TWO, events=ev,
                  learner={"kind": "random"})
    log = simulate(sc, 5, hours=1.0)
    first_low = log.visits[log.visits.circuit == 1].iloc[0]
    ev_log = log.events[log.events.robot >= 0]
    assert len(ev_log) == 1
    assert ev_log.robot.iloc[0] == first_low.robot and ev_log.time_s.iloc[0] == first_low.time_s
    assert log.robots.removed_s.notna().sum() == 1
    assert len(log.end_state["robots"]) == 3
    # The broken robot makes no traversal after its breakdown.
    gone = log.traversals[log.traversals.robot == first_low.robot]
    assert (gone.end_s <= first_low.time_s).all()


def test_set_value_and_add_robot_events():
    ev = [
        {"at_hours": 0.5, "kind": "set_value", "circuit": "high", "value": 3000.0},
        {"at_hours": 0.25, "kind": "add_robot", "speed": 0.3, "name": "new", "circuit": "low"},
    ]
    log = simulate(paper_like(events=ev), 4, hours=1.0)
    tr = log.traversals[log.traversals.circuit == 0]
    before, after = tr[tr.end_s < 1800], tr[tr.end_s >= 1800]
    assert set(before.value) == {2200.0} and set(after.value) == {3000.0}
    assert (tr.reward == tr.value / tr.duration_s).all()
    new = log.robots.set_index("name").loc["new"]
    assert new.added_s == 900.0 and new.start_circuit == 1 and new.speed == 0.3
    assert log.traversals[log.traversals.robot == new.robot].start_s.min() == 900.0


def test_continue_from_end_state_keeps_q_tables_and_positions():
    sc = paper_like()
    first = simulate(sc, 21, hours=1.0)
    second = simulate(sc, 22, hours=0.5, start=first.end_state)
    q_end = first.q_snapshots[first.q_snapshots.time_s == 3600.0]
    q_start = second.q_snapshots[second.q_snapshots.time_s == 0.0]
    pd.testing.assert_frame_equal(
        q_end.drop(columns="time_s").reset_index(drop=True),
        q_start.drop(columns="time_s").reset_index(drop=True),
    )
    assert second.robots.name.tolist() == first.robots.name.tolist()
    last = first.visits.groupby("robot").circuit.last()
    assert second.robots.set_index("robot").start_circuit.to_dict() == last.to_dict()
    # A robot whose last visit was a source finishes that traversal first, on that circuit.
    for rob in first.end_state["robots"]:
        if rob["last_visit"]["target"] == "source":
            tr = second.traversals[second.traversals.robot == rob["robot"]].iloc[0]
            assert tr.circuit == rob["last_visit"]["circuit"]
            assert tr.start_s == pytest.approx(-rob["traversal"]["elapsed_s"])


def test_fixed_allocation_keeps_assignment_after_breakdown():
    learner = {"kind": "fixed", "counts": {"high": 3, "low": 3}}
    ev = [{"at_hours": 0.5, "kind": "remove_robot", "robot": "r1"}]
    log = simulate(paper_like(learner=learner, events=ev), 2, hours=1.0)
    per_robot = log.traversals.groupby("robot").circuit.unique()
    # Largest shortfall first, ties to the lower index: shortfalls (3,3) -> 0, (2,3) -> 1,
    # (2,2) -> 0, (1,2) -> 1, (1,1) -> 0, (0,1) -> 1. Robot 0 breaks down; nobody moves.
    assert {r: c.tolist() for r, c in per_robot.items()} == {
        0: [0], 1: [1], 2: [0], 3: [1], 4: [0], 5: [1]
    }
    assert log.traversals[log.traversals.robot == 0].end_s.max() < 1800


def test_bad_trial_length_and_starts():
    sc = paper_like()
    with pytest.raises(ModelError):
        simulate(sc, 1, hours=-1.0)
    with pytest.raises(ModelError):
        run_seeds(sc, [1, 2], starts=[None])
    with pytest.raises(ModelError):
        simulate(sc, 1, start={"robots": "nope"})


@pytest.mark.parametrize("kind", ["wolf-phc", "random"])
def test_other_learners_run_and_continue(kind):
    sc = paper_like(learner={"kind": kind})
    first = simulate(sc, 5, hours=0.5)
    assert len(first.traversals) > 100
    states = {r["robot"]: r["learner"] for r in first.end_state["robots"]}
    assert all(s["kind"] == kind for s in states.values())
    second = simulate(sc, 6, hours=0.2, start=first.end_state)
    assert len(second.traversals) > 0
    if kind == "wolf-phc":
        # policies carried over: the first snapshot of the continuation is the last of the first
        a = first.q_snapshots[first.q_snapshots.time_s == 1800.0].q.to_numpy()
        b = second.q_snapshots[second.q_snapshots.time_s == 0.0].q.to_numpy()
        assert np.array_equal(a, b)


def test_events_after_the_end_and_unmatched_removals():
    ev = [
        {"at_hours": 2.0, "kind": "remove_robot", "robot": "r1"},
        {"at_hours": 0.1, "kind": "remove_robot", "robot": "r1"},
        {"at_hours": 0.2, "kind": "remove_robot", "robot": "r1"},  # already gone
    ]
    log = simulate(paper_like(events=ev), 1, hours=1.0)
    assert log.events.robot.tolist() == [0, -1]
    assert "skipped" in log.events.detail.iloc[1]


def test_get_backend():
    from tavc_sched._errors import SolverError
    from tavc_sched.simulation.backends import get_backend
    from tavc_sched.simulation.backends.queueing import engine

    assert get_backend("queueing") is engine
    with pytest.raises(ModelError, match="backend"):
        get_backend("nope")
    try:
        spatial = get_backend("spatial")
    except SolverError:
        pass  # not installed: a clear error
    else:
        assert callable(spatial.run_seeds)


def test_log_invariants_with_events():
    # Structural checks that hold for any run: each traversal ends with a delivery at its
    # circuit's sink at end_s and is preceded by a pick-up at its source; a robot's
    # traversals do not overlap; nobody acts after removal or before being added.
    ev = [
        {"at_hours": 0.3, "kind": "remove_robot", "circuit": "high"},
        {"at_hours": 0.4, "kind": "add_robot", "speed": 0.3, "circuit": "high"},
        {"at_hours": 0.6, "kind": "remove_robot", "circuit": "low"},
    ]
    log = simulate(paper_like(events=ev, learner={"selection": "softmax"}), 9, hours=1.0)
    v, tr, rob = log.visits, log.traversals, log.robots.set_index("robot")
    sinks = v[v.target == "sink"].set_index(["robot", "time_s"]).circuit
    for t in tr.itertuples():
        assert sinks.loc[(t.robot, t.end_s)] == t.circuit
        picks = v[(v.robot == t.robot) & (v.target == "source") & (v.time_s > t.start_s) & (v.time_s < t.end_s)]
        assert picks.circuit.tolist() == [t.circuit]
    for r, g in tr.sort_values("start_s").groupby("robot"):
        assert (g.start_s.to_numpy()[1:] >= g.end_s.to_numpy()[:-1] - 1e-9).all()
        assert g.start_s.min() >= rob.added_s[r]
        if not np.isnan(rob.removed_s[r]):
            assert v[v.robot == r].time_s.max() <= rob.removed_s[r]
    assert len(log.end_state["robots"]) == 6 - 2 + 1
